#include "transport/run_member.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <set>

#include "base/clock.h"
#include "config/config.h"
#include "transport/contest.h"
#include "transport/sequence.h"
#include "transport/validate.h"

namespace uavmec::transport {
namespace {

// Waits are sliced so that a signal ends them within this long.
constexpr dds_duration_t kWaitSlice = DDS_MSECS(50);
constexpr int64_t kRefusalGraceNs = 2'000'000'000;

}  // namespace

config::RunConfig LoadJoinConfig(const JoinOptions& join) {
  config::RunConfig cfg = config::LoadConfigFile(join.config_path);
  if (join.seed) cfg.mutable_run()->set_seed(*join.seed);
  cfg.mutable_run()->set_name(join.run);
  config::ValidateConfig(cfg);
  return cfg;
}

std::unique_ptr<uavmec_RunInfo> WaitForRunInfo(const RunSession& session, const std::string& run,
                                               int domain, double timeout_s,
                                               const RunInfoFilter& filter,
                                               bool stop_on_contested) {
  Reader<uavmec_RunInfo> reader(session.subscriber());
  auto info = std::make_unique<uavmec_RunInfo>();
  bool got = false;
  // The first sample heard of each incarnation, to tell a forgery of one (contest.h).
  std::map<uint64_t, std::unique_ptr<uavmec_RunInfo>> first;
  ContestLedger contests(stop_on_contested);
  const Stream stream{"RunInfo"};
  std::string refusal;
  int64_t refused_ns = 0;
  std::set<std::string> logged;
  const int64_t deadline = MonotonicNs() + NsFromSeconds(timeout_s);
  while (!got) {
    process::ThrowIfStopped();
    // RunInfo has no sequences (its strings are inline arrays), so a plain copy owns everything.
    reader.Take([&](const uavmec_RunInfo& s, const dds_sample_info_t& sample) {
      auto& seen = first[s.incarnation];
      if (!seen) seen = std::make_unique<uavmec_RunInfo>(s);
      const bool forged = !SameRunInfo(*seen, s);
      contests.Count(stream, reader.handle(), sample.publication_handle, !forged);
      if (forged && contests.MarkContested(stream)) {
        spdlog::error("contested stream RunInfo: two samples claim learner incarnation {}: {}",
                      IncarnationText(s.incarnation), contests.Describe(stream));
      }
      if (got) return;
      std::string why;
      if (s.protocol_version != uavmec_kProtocolVersion) {
        why = "a learner speaks protocol version " + std::to_string(s.protocol_version) +
              ", this build " + std::to_string(uavmec_kProtocolVersion) +
              ": rebuild from the same IDL";
      } else if (const SampleCheck check = CheckRunInfo(s); !check.ok()) {
        why = "a RunInfo is invalid: " + check.message();
      } else if (filter) {
        why = filter(s);
      }
      if (why.empty()) {
        std::memcpy(info.get(), &s, sizeof s);
        got = true;
        return;
      }
      refusal = why;
      refused_ns = MonotonicNs();
      if (logged.insert(why).second) {
        spdlog::warn("passing over a RunInfo from {}: {}", std::string(s.learner_id), why);
      }
    });
    if (const std::string why = contests.StopBecause(); !why.empty()) {
      throw process::ExitError(process::kExitContested, why + " (run.on_contested STOP)");
    }
    if (got) break;
    // The real learner's RunInfo comes with the same discovery as a stranger's: a refusal that
    // nothing better followed within the grace is the answer.
    if (!refusal.empty() && MonotonicNs() - refused_ns >= kRefusalGraceNs) {
      throw process::ExitError(process::kExitConfigMismatch, refusal);
    }
    if (MonotonicNs() >= deadline) {
      if (!refusal.empty()) throw process::ExitError(process::kExitConfigMismatch, refusal);
      throw process::ExitError(process::kExitLearnerGone,
                               "no RunInfo for run '" + run + "' on domain " +
                                   std::to_string(domain) + " within " +
                                   std::to_string(static_cast<int>(timeout_s)) +
                                   " s: is the learner running with the same --run, --domain and "
                                   "CYCLONEDDS_URI?");
    }
    reader.WaitForData(kWaitSlice);
  }
  if (std::strncmp(info->run_id, run.c_str(), sizeof info->run_id) != 0) {
    spdlog::warn("RunInfo names run '{}' in partition '{}'", info->run_id, run);
  }
  return info;
}

config::RunConfig WithLearnersChoices(const config::RunConfig& mine, const uavmec_RunInfo& info) {
  config::RunConfig c = mine;
  c.mutable_run()->set_replicas(static_cast<int>(info.replicas));
  c.mutable_run()->set_groups(static_cast<int>(info.groups));
  c.mutable_run()->set_sync(info.sync_mode);
  c.mutable_run()->set_sync_lag(static_cast<int>(info.sync_lag));
  return c;
}

bool SameRunInfo(const uavmec_RunInfo& a, const uavmec_RunInfo& b) {
  const auto same_text = [](const char* x, const char* y, size_t n) {
    return std::strncmp(x, y, n) == 0;
  };
  return same_text(a.run_id, b.run_id, sizeof a.run_id) &&
         a.protocol_version == b.protocol_version && a.config_hash == b.config_hash &&
         a.num_uavs == b.num_uavs && a.obs_dim == b.obs_dim && a.flight_dim == b.flight_dim &&
         a.alloc_dim == b.alloc_dim && a.slots == b.slots && a.replicas == b.replicas &&
         a.groups == b.groups && a.sync_mode == b.sync_mode && a.sync_lag == b.sync_lag &&
         a.actor_kind == b.actor_kind && a.flight_params == b.flight_params &&
         a.alloc_params == b.alloc_params && a.incarnation == b.incarnation &&
         same_text(a.learner_id, b.learner_id, sizeof a.learner_id) &&
         a.resumed_version == b.resumed_version &&
         same_text(a.config_text, b.config_text, sizeof a.config_text);
}

config::RunConfig LearnerConfig(const uavmec_RunInfo& info) {
  return config::ParseConfig(std::string(info.config_text), "RunInfo.config_text");
}

std::string ConfigMismatch(const config::RunConfig& mine, const uavmec_RunInfo& info) {
  // The learner's config text is parsed only to name a difference the hashes already showed.
  if (config::RolloutConfigHash(mine) == info.config_hash) return "";
  std::optional<config::RunConfig> learners;
  std::string unreadable;
  try {
    learners = LearnerConfig(info);
  } catch (const std::exception& e) {
    unreadable = e.what();
  }
  const std::string diff =
      config::RolloutMismatch(mine, info.config_hash, learners ? &*learners : nullptr, unreadable);
  return diff.empty() ? "" : "config mismatch with the learner: " + diff;
}

void CheckSameConfig(const config::RunConfig& mine, const uavmec_RunInfo& info) {
  const std::string mismatch = ConfigMismatch(mine, info);
  if (!mismatch.empty()) throw process::ExitError(process::kExitConfigMismatch, mismatch);
}

LearnerWatch::LearnerWatch(const RunSession& session)
    : reader_(session.subscriber()), last_heard_ns_(MonotonicNs()) {}

void LearnerWatch::Follow(uint64_t incarnation) {
  if (following_ && incarnation == incarnation_) return;
  following_ = true;
  incarnation_ = incarnation;
  finished_ = expert_full_ = false;
  expert_samples_ = expert_capacity_ = 0;
  waiting_batch_ = -1;
  missing_.clear();
  last_heard_ns_ = MonotonicNs();
}

void LearnerWatch::Poll() {
  reader_.Take([this](const uavmec_LearnerStatus& s, const dds_sample_info_t&) {
    heard_ns_[s.incarnation] = MonotonicNs();
    if (following_ && s.incarnation != incarnation_) return;
    last_heard_ns_ = MonotonicNs();
    if (s.finished) finished_ = true;
    expert_full_ = s.expert_full;
    expert_samples_ = s.expert_samples;
    expert_capacity_ = s.expert_capacity;
    waiting_batch_ = s.waiting_batch;
    const auto missing = View(s.missing);
    missing_.assign(missing.begin(), missing.begin() + missing.size);
  });
}

double LearnerWatch::SilentFor() const { return (MonotonicNs() - last_heard_ns_) * 1e-9; }

void LearnerWatch::Rearm() { last_heard_ns_ = MonotonicNs(); }

bool LearnerWatch::Alive(uint64_t incarnation) const {
  const auto it = heard_ns_.find(incarnation);
  return it != heard_ns_.end() && (MonotonicNs() - it->second) * 1e-9 < kLearnerHeardS;
}

bool LearnerWatch::Missing(uint32_t group, uint32_t uav, uint32_t num_uavs) const {
  const uint32_t sender = group * num_uavs + uav;
  return std::find(missing_.begin(), missing_.end(), sender) != missing_.end();
}

}  // namespace uavmec::transport
