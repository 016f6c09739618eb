#include "learner/dds_learner.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <set>

#include "base/clock.h"
#include "config/config.h"
#include "eval/json.h"
#include "learner/fragment_sequence.h"
#include "rl/checkpoint_io.h"
#include "rl/metrics.h"
#include "transport/convert.h"
#include "transport/endpoint.h"
#include "transport/entity.h"
#include "transport/ownership.h"
#include "transport/run_member.h"
#include "transport/validate.h"

namespace uavmec::learner {
namespace {

using process::ExitError;
using process::StopRequested;
using transport::Ownership;
using SenderKey = std::pair<std::uint32_t, std::uint32_t>;  // (group, uav)

// How long a starting learner listens for another learner of the same run before it speaks.
constexpr auto kOtherLearnerProbe = std::chrono::milliseconds(1500);
// A learner that has not updated for this long publishes its current weights again.
constexpr double kRepublishWeightsS = 2;

// Random per process start, never 0 (0 reads as "none" in a zeroed sample).
std::uint64_t NewIncarnation() {
  std::random_device rd;
  std::uint64_t x = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  x ^= static_cast<std::uint64_t>(::getpid()) * 0x9e3779b97f4a7c15ull;
  return x == 0 ? 1 : x;
}

class DdsLearner {
 public:
  explicit DdsLearner(const LearnerOptions& o)
      : o_(o),
        cfg_(o.config),
        params_(config::ToSimParams(cfg_)),
        core_(cfg_, o.threads),
        session_(cfg_.run().name(), o.domain),
        other_status_reader_(session_.subscriber()),
        run_info_writer_(session_.publisher()),
        weights_writer_(session_.publisher()),
        status_writer_(session_.publisher()),
        trajectory_reader_(session_.subscriber()),
        expert_reader_(session_.subscriber()),
        process_id_(transport::ProcessId("learner")),
        incarnation_(NewIncarnation()) {}

  int Run() {
    std::filesystem::create_directories(o_.out_dir);
    const std::string ckpt_path = o_.out_dir + "/latest.ckpt";
    for (const std::string& tmp : rl::RemoveStaleCheckpointTemps(ckpt_path)) {
      Log("removed {}, left by a learner killed while writing a checkpoint", tmp);
    }
    if (!o_.resume_dir.empty()) {
      const std::string from = o_.resume_dir + "/latest.ckpt";
      core_.Restore(rl::ReadCheckpointFile(from));
      resumed_version_ = core_.min_version();
      Log("resumed from {} at {} episodes, version {}", from, core_.episodes(),
          core_.min_version());
    }
    RefuseIfAnotherLearner();
    metrics_ = std::make_unique<rl::MetricsWriter>(
        o_.out_dir + "/metrics.csv", !o_.resume_dir.empty(), core_.algorithm().MetricNames());
    PublishRunInfo();
    for (int u = 0; u < core_.num_uavs(); ++u) PublishWeights(u);
    Log("incarnation {} ({})", transport::IncarnationText(incarnation_), process_id_);
    start_ = last_progress_ = last_wait_report_ = last_weights_ = std::chrono::steady_clock::now();
    start_episodes_ = core_.episodes();
    auto last_status = start_;
    const std::int64_t total = cfg_.run().episodes();
    const double stall_s = cfg_.run().stall_timeout_s();
    bool stalled = false;
    while (!StopRequested() && core_.episodes() < total) {
      trajectory_reader_.WaitForData(DDS_MSECS(20));
      TakeExpert();
      TakeTrajectories();
      if (!core_.NeedsExpert() || core_.ExpertBufferFull()) Update();
      const auto now = std::chrono::steady_clock::now();
      if (now - last_status > std::chrono::milliseconds(250)) {
        PublishStatus(false);
        WarnAboutOtherLearners();
        last_status = now;
      }
      const double idle = SecondsSince(last_progress_);
      // Weights that a worker lost (a sample pushed out of its reader's cache by a flood, a
      // delivery lost over a cut) would leave it waiting forever: while nothing moves, the
      // current version is published again (a worker ignores a version it already holds).
      if (idle >= kRepublishWeightsS && SecondsSince(last_weights_) >= kRepublishWeightsS) {
        for (int u = 0; u < core_.num_uavs(); ++u) PublishWeights(u);
        last_weights_ = now;
      }
      if (idle >= transport::kWaitReportS &&
          SecondsSince(last_wait_report_) >= transport::kWaitReportS) {
        Log("waiting {:.0f} s for {}", idle, WaitingFor());
        last_wait_report_ = now;
      }
      if (stall_s > 0 && idle >= stall_s) {
        stalled = true;
        break;
      }
    }
    rl::WriteCheckpointFile(ckpt_path, core_.ToCheckpoint());
    WriteSummary(!StopRequested() && !stalled, stalled);
    if (stalled) {
      const std::string what = WaitingFor();
      spdlog::error(
          "stalled: no update for {:.0f} s (run.stall_timeout_s) while waiting for {}; checkpoint "
          "{} written at version {}; exiting {}",
          stall_s, what, ckpt_path, core_.min_version(), process::kExitStalled);
      return process::kExitStalled;
    }
    if (StopRequested()) {
      Log("stopped by signal at {} episodes, version {}; checkpoint written", core_.episodes(),
          core_.min_version());
      return 0;
    }
    // Best-effort status: say "finished" for a while so every worker hears it. What still
    // arrives is taken and dropped meanwhile: a reader left full of samples (a writer that goes
    // on, such as a stranger's) did not let go at deletion (Cyclone 0.10.2 blocked in
    // dds_delete).
    for (int i = 0; i < 20; ++i) {
      PublishStatus(true);
      dds_sleepfor(DDS_MSECS(100));
      DiscardInbound();
    }
    Log("finished: {} episodes, version {}, checkpoint {}/latest.ckpt", core_.episodes(),
        core_.min_version(), o_.out_dir);
    return 0;
  }

 private:
  // Information for the operator; --quiet keeps only warnings and errors.
  template <typename... A>
  void Log(fmt::format_string<A...> format, A&&... args) {
    if (!o_.quiet) spdlog::info(format, std::forward<A>(args)...);
  }

  // Counts a drop and logs it once per (cause, sender).
  void Drop(const std::string& cause, const std::string& sender, const std::string& detail) {
    core_.CountDrop(cause);
    if (logged_.insert(cause + "|" + sender).second) {
      spdlog::warn("dropped {} sample from {}: {} (logged once per cause and sender)", cause,
                   sender, detail);
    }
  }

  // Why the run is off the bit-reproducible path ("" while it is on it).
  std::string NotReproducibleBecause() const {
    if (!cfg_.run().sync()) return "async mode";
    if (core_.fallback_slots() > 0) {
      return std::to_string(core_.fallback_slots()) +
             " slot(s) played on a fallback peer position (a UavState arrived late)";
    }
    return "";
  }

  // What the next update waits for, in words: the expert buffer, or (sync) the missing senders
  // of the batch it needs.
  std::string WaitingFor() const {
    if (core_.NeedsExpert() && !core_.ExpertBufferFull()) {
      const rl::ExpertFill fill = core_.expert_fill();
      return "the expert buffer: " + std::to_string(fill.samples) + " / " +
             std::to_string(fill.capacity) + " samples (from uavmec_expert)";
    }
    if (!cfg_.run().sync()) return "trajectories (async: any batch)";
    const auto missing = core_.MissingSenders();
    std::string s = "batch " + std::to_string(core_.NeededBatch()) + " from";
    constexpr std::size_t kNamed = 6;
    for (std::size_t i = 0; i < missing.size() && i < kNamed; ++i) {
      s += (i ? ", group " : " group ") + std::to_string(missing[i].first) + " uav " +
           std::to_string(missing[i].second);
    }
    if (missing.size() > kNamed) s += " and " + std::to_string(missing.size() - kNamed) + " more";
    if (missing.empty()) s = "its update (every trajectory is in)";
    return s;
  }

  // Listens for kOtherLearnerProbe before this learner speaks: a live learner of the same run
  // (another incarnation, not finished) would have both take the workers; refuse, naming it.
  void RefuseIfAnotherLearner() {
    const auto until = std::chrono::steady_clock::now() + kOtherLearnerProbe;
    while (std::chrono::steady_clock::now() < until && !StopRequested()) {
      TakeOtherStatus();
      if (!others_.empty()) {
        const auto& [id, version] = *others_.begin();
        throw ExitError(process::kExitAnotherLearner,
                        "another learner is running run '" + cfg_.run().name() + "': " + id +
                            " at version " + std::to_string(version) +
                            "; stop it first, or give this one another --run");
      }
      other_status_reader_.WaitForData(DDS_MSECS(50));
    }
  }

  void TakeOtherStatus() {
    other_status_reader_.Take([this](const uavmec_LearnerStatus& s, const dds_sample_info_t&) {
      if (s.incarnation == incarnation_ || s.finished) return;
      others_[std::string(s.process_id) + " (incarnation " +
              transport::IncarnationText(s.incarnation) + ")"] = s.version;
    });
  }

  // A learner that started at the same moment (both probes came up empty) shows up here.
  void WarnAboutOtherLearners() {
    TakeOtherStatus();
    for (const auto& [id, version] : others_) {
      if (warned_others_.insert(id).second) {
        spdlog::warn(
            "another learner speaks for run '{}': {} at version {}; workers follow the first one "
            "they joined",
            cfg_.run().name(), id, version);
      }
    }
  }

  // What the run saw, for people and for the integration tests: versions, acceptance per sender,
  // gaps and drops by cause, whether it stayed reproducible.
  void WriteSummary(bool finished, bool stalled = false) {
    eval::Json j;
    j.BeginObject().Key("finished").Bool(finished);
    j.Key("stalled").Bool(stalled);
    if (stalled) j.Key("waiting_for").Str(WaitingFor());
    j.Key("incarnation")
        .Str(transport::IncarnationText(incarnation_))
        .Key("resumed_version")
        .Int(resumed_version_);
    j.Key("episodes").Int(core_.episodes()).Key("version").Int(core_.min_version());
    j.Key("updates").Int(core_.updates()).Key("accepted").Int(accepted_);
    j.Key("fragment_gaps").Int(gaps_).Key("expert_samples").Int(expert_received_);
    const std::string why = NotReproducibleBecause();
    j.Key("reproducible").Bool(why.empty()).Key("not_reproducible_because").Str(why);
    j.Key("fallback_slots").Int(core_.fallback_slots());
    j.Key("drops").BeginObject();
    for (const auto& [cause, n] : core_.drops()) j.Key(cause.c_str()).Int(n);
    j.EndObject().Key("senders").BeginArray();
    for (const auto& [key, st] : senders_) {
      j.BeginObject().Key("group").Int(key.first).Key("uav").Int(key.second);
      j.Key("last_seq").Int(st.last()).Key("accepted").Int(accepted_by_sender_[key]);
      j.Key("fallback_slots").Int(fallback_by_sender_[key]).EndObject();
    }
    j.EndArray().EndObject();
    const std::string path = o_.out_dir + "/learner_summary.json";
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + path);
    std::fprintf(f, "%s\n", j.str().c_str());
    std::fclose(f);
  }

  void PublishRunInfo() {
    auto info = std::make_unique<uavmec_RunInfo>();
    std::memset(info.get(), 0, sizeof(*info));
    transport::CopyString(info->run_id, sizeof info->run_id, cfg_.run().name());
    info->protocol_version = uavmec_kProtocolVersion;
    info->config_hash = config::RolloutConfigHash(cfg_);
    info->num_uavs = params_.num_uavs;
    info->obs_dim = params_.ObsDim();
    info->flight_dim = rl::kFlightDim;
    info->alloc_dim = params_.AllocDim();
    info->slots = params_.slots;
    info->replicas = cfg_.run().replicas();
    info->groups = cfg_.run().groups();
    info->sync_mode = cfg_.run().sync();
    info->sync_lag = static_cast<std::uint32_t>(cfg_.run().sync_lag());
    info->actor_kind = static_cast<std::uint32_t>(rl::ActorKindOf(cfg_.run().algorithm()));
    const rl::ActorWeights w = core_.Weights(0);
    info->flight_params = static_cast<std::uint32_t>(w.flight.size());
    info->alloc_params = static_cast<std::uint32_t>(w.alloc.size());
    info->incarnation = incarnation_;
    transport::CopyString(info->learner_id, sizeof info->learner_id, process_id_);
    info->resumed_version = resumed_version_;
    const std::string text = config::ConfigToText(cfg_);
    if (text.size() >= sizeof info->config_text)
      throw std::runtime_error("config text exceeds the RunInfo bound");
    transport::CopyString(info->config_text, sizeof info->config_text, text);
    dims_ = transport::RunDims::FromRunInfo(*info);
    run_info_writer_.Write(*info);
  }

  void PublishWeights(int uav) {
    const rl::ActorWeights w = core_.Weights(uav);
    uavmec_PolicyWeights sample;
    std::memset(&sample, 0, sizeof sample);
    transport::WeightsScratch keep;
    transport::BindWeights(w, &keep, &sample);
    sample.incarnation = incarnation_;
    weights_writer_.Write(sample);
  }

  void PublishStatus(bool finished) {
    uavmec_LearnerStatus s;
    std::memset(&s, 0, sizeof s);
    transport::CopyString(s.process_id, sizeof s.process_id, process_id_);
    transport::CopyString(s.run_id, sizeof s.run_id, cfg_.run().name());
    s.incarnation = incarnation_;
    s.version = static_cast<std::uint32_t>(core_.min_version());
    s.episodes = static_cast<std::uint32_t>(core_.episodes());
    s.env_steps = static_cast<std::uint64_t>(core_.env_steps());
    s.trajectories = static_cast<std::uint32_t>(accepted_);
    s.expert_full = core_.ExpertBufferFull();
    const rl::ExpertFill fill = core_.expert_fill();
    s.expert_samples = static_cast<std::uint32_t>(fill.samples);
    s.expert_capacity = static_cast<std::uint32_t>(fill.capacity);
    for (const std::string& cause : transport::FillDropCounters(core_.drops(), &s)) {
      if (logged_.insert("unknown cause|" + cause).second) {
        spdlog::warn(
            "drop cause '{}' (from the checkpoint) has no LearnerStatus field; see "
            "learner_summary.json",
            cause);
      }
    }
    s.policy_lag_mean = static_cast<float>(core_.last_policy_lag_mean());
    s.policy_lag_max = static_cast<std::uint32_t>(core_.last_policy_lag_max());
    s.fragment_gaps = static_cast<std::uint32_t>(gaps_);
    s.fallback_slots = static_cast<std::uint32_t>(core_.fallback_slots());
    s.reproducible = NotReproducibleBecause().empty();
    s.finished = finished;
    // A learner that waits for the expert needs no particular batch yet.
    const bool expert_first = core_.NeedsExpert() && !core_.ExpertBufferFull();
    s.waiting_batch = expert_first ? -1 : core_.NeededBatch();
    std::vector<std::uint32_t> missing;
    if (!expert_first && !finished) {
      for (const auto& [g, u] : core_.MissingSenders()) {
        missing.push_back(static_cast<std::uint32_t>(g * core_.num_uavs() + u));
      }
    }
    transport::BindSequence(&s.missing, missing, uavmec_kMaxSenders, "missing");
    transport::CopyString(s.waiting_for, sizeof s.waiting_for, finished ? "" : WaitingFor());
    status_writer_.Write(s);
  }

  void DiscardInbound() {
    trajectory_reader_.Take([](const uavmec_Trajectory&, const dds_sample_info_t&) {});
    expert_reader_.Take([](const uavmec_ExpertSamples&, const dds_sample_info_t&) {});
    other_status_reader_.Take([](const uavmec_LearnerStatus&, const dds_sample_info_t&) {});
  }

  void TakeExpert() {
    expert_reader_.Take([this](const uavmec_ExpertSamples& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const std::string sender = "expert uav " + std::to_string(s.uav);
      const transport::SampleCheck check = transport::CheckExpertSamples(s, dims_);
      if (!check.ok())
        return Drop(std::string("expert_") + transport::RejectCauseName(check.cause()), sender,
                    check.message());
      if (expert_owner_.Check(s.uav, info.publication_handle, expert_reader_.handle()) ==
          Ownership::kImpostor) {
        return Drop("expert_impostor", sender, "a second expert writer while the first is there");
      }
      const std::string cause = core_.AddExpertSamples(transport::ToExpertSamples(s));
      if (cause.empty()) {
        expert_received_ += s.count;
      } else if (logged_.insert(cause + "|" + sender).second) {
        spdlog::warn("dropped {} sample from {} (logged once)", cause, sender);
      }
    });
  }

  void TakeTrajectories() {
    trajectory_reader_.Take([this](const uavmec_Trajectory& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const std::string sender =
          "group " + std::to_string(s.group) + " uav " + std::to_string(s.uav);
      if (std::strncmp(s.run_id, cfg_.run().name().c_str(), sizeof s.run_id) != 0) {
        return Drop("run", sender, "run id '" + std::string(s.run_id) + "'");
      }
      // The key must name a real sender before it gets bookkeeping of its own.
      if (s.uav >= dims_.num_uavs || s.group >= static_cast<std::uint32_t>(cfg_.run().groups())) {
        return Drop("range", sender, "no such sender (uav or group out of range)");
      }
      // One writer speaks for a (group, uav) while it is there (transport/ownership.h).
      const SenderKey key{s.group, s.uav};
      switch (trajectory_owner_.Check(key, info.publication_handle, trajectory_reader_.handle())) {
        case Ownership::kImpostor:
          return Drop("impostor", sender,
                      "a second writer for this (group, uav) while the first is there");
        case Ownership::kTakeover:
          Log("a new writer took over {} (the previous one is gone)", sender);
          senders_[key] = FragmentSequence{};
          break;
        case Ownership::kOwner:
          break;
      }
      // Sequence next, on every message of the sender, so a gap means a message that never
      // arrived, not one that arrived malformed. A re-sent batch fills its gap.
      FragmentSequence& st = senders_[key];
      if (st.Seen(s.fragment_seq)) {
        return Drop("duplicate", sender, "fragment_seq " + std::to_string(s.fragment_seq));
      }
      gaps_ = std::max<std::int64_t>(0, gaps_ + st.Take(s.fragment_seq));
      const transport::SampleCheck check = transport::CheckTrajectory(s, dims_);
      if (!check.ok()) {
        return Drop(transport::RejectCauseName(check.cause()), sender, check.message());
      }
      rl::Trajectory t = transport::ToTrajectory(s, params_.slots);
      const std::string cause = core_.AddTrajectory(std::move(t));
      if (!cause.empty()) {
        if (logged_.insert(cause + "|" + sender).second) {
          spdlog::warn("dropped {} trajectory from {} (version {})", cause, sender,
                       s.policy_version);
        }
        return;
      }
      ++accepted_;
      ++accepted_by_sender_[key];
      fallback_by_sender_[key] += s.fallback_slots;
    });
  }

  void Update() {
    const auto stats = core_.UpdateReady();
    if (stats.empty()) return;
    last_progress_ = std::chrono::steady_clock::now();
    for (int u = 0; u < core_.num_uavs(); ++u) PublishWeights(u);
    const auto now = std::chrono::steady_clock::now();
    const rl::RoundMetrics m = rl::MakeRoundMetrics(
        core_, stats, std::chrono::duration<double>(now - start_).count(), start_episodes_);
    metrics_->Write(m);
    if (core_.updates() % cfg_.run().checkpoint_every_updates() == 0) {
      rl::WriteCheckpointFile(o_.out_dir + "/latest.ckpt", core_.ToCheckpoint());
    }
    if (!o_.quiet && (core_.episodes() >= cfg_.run().episodes() ||
                      now - last_print_ > std::chrono::seconds(1))) {
      std::printf("%s  gaps %lld\n", rl::ProgressLine(m, cfg_.run().episodes()).c_str(),
                  static_cast<long long>(gaps_));
      std::fflush(stdout);
      last_print_ = now;
    }
  }

  LearnerOptions o_;
  config::RunConfig cfg_;
  sim::SimParams params_;
  rl::LearnerCore core_;
  transport::RunSession session_;
  // Created before this learner's own status writer, so it only ever hears others (and itself,
  // told apart by incarnation).
  transport::Reader<uavmec_LearnerStatus> other_status_reader_;
  transport::Writer<uavmec_RunInfo> run_info_writer_;
  transport::Writer<uavmec_PolicyWeights> weights_writer_;
  transport::Writer<uavmec_LearnerStatus> status_writer_;
  transport::Reader<uavmec_Trajectory> trajectory_reader_;
  transport::Reader<uavmec_ExpertSamples> expert_reader_;
  transport::WriterOwnership<SenderKey> trajectory_owner_;
  transport::WriterOwnership<std::uint32_t> expert_owner_;
  transport::RunDims dims_;
  std::unique_ptr<rl::MetricsWriter> metrics_;
  std::string process_id_;
  const std::uint64_t incarnation_;
  std::int64_t resumed_version_ = -1;
  std::map<std::string, std::int64_t> others_;  // other live learners of this run: id -> version
  std::set<std::string> warned_others_;
  std::map<SenderKey, FragmentSequence> senders_;
  std::map<SenderKey, std::int64_t> accepted_by_sender_, fallback_by_sender_;
  std::set<std::string> logged_;
  std::int64_t gaps_ = 0, accepted_ = 0, expert_received_ = 0;
  std::int64_t start_episodes_ = 0;
  std::chrono::steady_clock::time_point start_, last_print_, last_progress_, last_wait_report_,
      last_weights_;
};

}  // namespace

int RunDds(const LearnerOptions& options) {
  DdsLearner learner(options);
  return learner.Run();
}

}  // namespace uavmec::learner
