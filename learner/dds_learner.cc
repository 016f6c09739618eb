#include "learner/dds_learner.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "config/config.h"
#include "eval/json.h"
#include "rl/checkpoint_io.h"
#include "rl/metrics.h"
#include "transport/convert.h"
#include "transport/endpoint.h"
#include "transport/entity.h"
#include "transport/validate.h"

namespace uavmec::learner {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

// Duplicate and gap detection per sender. A restarted worker is a new DDS writer (a new
// publication handle) and starts its fragment_seq again at 0.
struct SenderState {
  dds_instance_handle_t writer = 0;
  std::int64_t last_seq = -1;
};

class DdsLearner {
 public:
  explicit DdsLearner(const LearnerOptions& o)
      : o_(o),
        cfg_(o.config),
        params_(config::ToSimParams(cfg_)),
        core_(cfg_, o.threads),
        session_(cfg_.run().name(), o.domain),
        run_info_writer_(session_.publisher()),
        weights_writer_(session_.publisher()),
        status_writer_(session_.publisher()),
        trajectory_reader_(session_.subscriber()),
        expert_reader_(session_.subscriber()),
        process_id_(transport::ProcessId("learner")) {}

  int Run() {
    std::filesystem::create_directories(o_.out_dir);
    if (!o_.resume_dir.empty()) {
      core_.Restore(rl::ReadCheckpointFile(o_.resume_dir + "/latest.ckpt"));
      Log("resumed at %lld episodes, version %lld", static_cast<long long>(core_.episodes()),
          static_cast<long long>(core_.min_version()));
    }
    metrics_ = std::make_unique<rl::MetricsWriter>(
        o_.out_dir + "/metrics.csv", !o_.resume_dir.empty(), core_.algorithm().MetricNames());
    PublishRunInfo();
    for (int u = 0; u < core_.num_uavs(); ++u) PublishWeights(u);
    start_ = std::chrono::steady_clock::now();
    start_episodes_ = core_.episodes();
    auto last_status = start_;
    const std::int64_t total = cfg_.run().episodes();
    while (!g_stop && core_.episodes() < total) {
      trajectory_reader_.WaitForData(DDS_MSECS(20));
      TakeExpert();
      TakeTrajectories();
      if (!core_.NeedsExpert() || core_.ExpertBufferFull()) Update();
      const auto now = std::chrono::steady_clock::now();
      if (now - last_status > std::chrono::milliseconds(250)) {
        PublishStatus(false);
        last_status = now;
      }
    }
    rl::WriteCheckpointFile(o_.out_dir + "/latest.ckpt", core_.ToCheckpoint());
    WriteSummary(!g_stop);
    if (g_stop) {
      Log("stopped by signal at %lld episodes, version %lld; checkpoint written",
          static_cast<long long>(core_.episodes()), static_cast<long long>(core_.min_version()));
      return 0;
    }
    // Best-effort status: say "finished" for a while so every worker hears it.
    for (int i = 0; i < 20; ++i) {
      PublishStatus(true);
      dds_sleepfor(DDS_MSECS(100));
    }
    Log("finished: %lld episodes, version %lld, checkpoint %s/latest.ckpt",
        static_cast<long long>(core_.episodes()), static_cast<long long>(core_.min_version()),
        o_.out_dir.c_str());
    return 0;
  }

 private:
  template <typename... A>
  void Log(const char* fmt, A... args) {
    if (o_.quiet) return;
    std::printf("[learner] ");
    std::printf(fmt, args...);
    std::printf("\n");
    std::fflush(stdout);
  }

  // Counts a drop and logs it once per (cause, sender).
  void Drop(const std::string& cause, const std::string& sender, const std::string& detail) {
    core_.CountDrop(cause);
    if (logged_.insert(cause + "|" + sender).second) {
      std::fprintf(stderr,
                   "[learner] dropped %s sample from %s: %s (logged once per cause and sender)\n",
                   cause.c_str(), sender.c_str(), detail.c_str());
    }
  }

  // What the run saw, for people and for the integration tests: versions, acceptance per sender,
  // gaps and drops by cause.
  void WriteSummary(bool finished) {
    eval::Json j;
    j.BeginObject().Key("finished").Bool(finished);
    j.Key("episodes").Int(core_.episodes()).Key("version").Int(core_.min_version());
    j.Key("updates").Int(core_.updates()).Key("accepted").Int(accepted_);
    j.Key("fragment_gaps").Int(gaps_).Key("expert_samples").Int(expert_received_);
    j.Key("drops").BeginObject();
    for (const auto& [cause, n] : core_.drops()) j.Key(cause.c_str()).Int(n);
    j.EndObject().Key("senders").BeginArray();
    for (const auto& [key, st] : senders_) {
      j.BeginObject().Key("group").Int(key.first).Key("uav").Int(key.second);
      j.Key("last_seq").Int(st.last_seq).Key("accepted").Int(accepted_by_sender_[key]).EndObject();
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
    weights_writer_.Write(sample);
  }

  void PublishStatus(bool finished) {
    uavmec_LearnerStatus s;
    std::memset(&s, 0, sizeof s);
    transport::CopyString(s.process_id, sizeof s.process_id, process_id_);
    transport::CopyString(s.run_id, sizeof s.run_id, cfg_.run().name());
    s.version = static_cast<std::uint32_t>(core_.min_version());
    s.episodes = static_cast<std::uint32_t>(core_.episodes());
    s.env_steps = static_cast<std::uint64_t>(core_.env_steps());
    s.trajectories = static_cast<std::uint32_t>(accepted_);
    s.expert_full = core_.ExpertBufferFull();
    s.expert_samples = static_cast<std::uint32_t>(expert_received_);
    auto drops = [this](const char* cause) {
      const auto it = core_.drops().find(cause);
      return it == core_.drops().end() ? 0u : static_cast<std::uint32_t>(it->second);
    };
    s.dropped_stale = drops("stale");
    s.dropped_future = drops("future");
    s.dropped_dims = drops("dims");
    s.dropped_range = drops("range") + drops("uav") + drops("group") + drops("run");
    s.dropped_non_finite = drops("non_finite");
    s.dropped_duplicate = drops("duplicate");
    s.fragment_gaps = static_cast<std::uint32_t>(gaps_);
    s.finished = finished;
    status_writer_.Write(s);
  }

  void TakeExpert() {
    expert_reader_.Take([this](const uavmec_ExpertSamples& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      const std::string sender = "expert uav " + std::to_string(s.uav);
      const transport::SampleCheck check = transport::CheckExpertSamples(s, dims_);
      if (!check.ok())
        return Drop(std::string("expert_") + transport::RejectCauseName(check.cause()), sender,
                    check.message());
      const std::string cause = core_.AddExpertSamples(transport::ToExpertSamples(s));
      if (cause.empty()) expert_received_ += s.count;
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
      // Sequence next, on every message of the sender, so a gap means a message that never
      // arrived, not one that arrived malformed.
      SenderState& st = senders_[{s.group, s.uav}];
      if (st.writer != info.publication_handle) st = SenderState{info.publication_handle, -1};
      if (static_cast<std::int64_t>(s.fragment_seq) <= st.last_seq) {
        return Drop("duplicate", sender, "fragment_seq " + std::to_string(s.fragment_seq));
      }
      if (st.last_seq >= 0) gaps_ += static_cast<std::int64_t>(s.fragment_seq) - st.last_seq - 1;
      st.last_seq = s.fragment_seq;
      const transport::SampleCheck check = transport::CheckTrajectory(s, dims_);
      if (!check.ok()) {
        return Drop(transport::RejectCauseName(check.cause()), sender, check.message());
      }
      rl::Trajectory t = transport::ToTrajectory(s, params_.slots);
      const std::int64_t lag = core_.version(s.uav) - t.policy_version;
      const std::string cause = core_.AddTrajectory(std::move(t));
      if (!cause.empty()) {
        if (logged_.insert(cause + "|" + sender).second) {
          std::fprintf(stderr, "[learner] dropped %s trajectory from %s (version %u)\n",
                       cause.c_str(), sender.c_str(), s.policy_version);
        }
        return;
      }
      ++accepted_;
      ++accepted_by_sender_[{s.group, s.uav}];
      lag_sum_ += lag;
      ++lag_count_;
    });
  }

  void Update() {
    const auto stats = core_.UpdateReady();
    if (stats.empty()) return;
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
      const double lag = lag_count_ ? static_cast<double>(lag_sum_) / lag_count_ : 0.0;
      std::printf("%s  lag %.2f  gaps %lld\n", rl::ProgressLine(m, cfg_.run().episodes()).c_str(),
                  lag, static_cast<long long>(gaps_));
      std::fflush(stdout);
      lag_sum_ = lag_count_ = 0;
      last_print_ = now;
    }
  }

  LearnerOptions o_;
  config::RunConfig cfg_;
  sim::SimParams params_;
  rl::LearnerCore core_;
  transport::RunSession session_;
  transport::Writer<uavmec_RunInfo> run_info_writer_;
  transport::Writer<uavmec_PolicyWeights> weights_writer_;
  transport::Writer<uavmec_LearnerStatus> status_writer_;
  transport::Reader<uavmec_Trajectory> trajectory_reader_;
  transport::Reader<uavmec_ExpertSamples> expert_reader_;
  transport::RunDims dims_;
  std::unique_ptr<rl::MetricsWriter> metrics_;
  std::string process_id_;
  std::map<std::pair<std::uint32_t, std::uint32_t>, SenderState> senders_;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::int64_t> accepted_by_sender_;
  std::set<std::string> logged_;
  std::int64_t gaps_ = 0, accepted_ = 0, expert_received_ = 0, lag_sum_ = 0, lag_count_ = 0;
  std::int64_t start_episodes_ = 0;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace

int RunDds(const LearnerOptions& options) {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = OnSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  DdsLearner learner(options);
  return learner.Run();
}

}  // namespace uavmec::learner
