#include "learner/dds_learner.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "base/clock.h"
#include "config/config.h"
#include "learner/fragment_sequence.h"
#include "learner/run_driver.h"
#include "process/process.h"
#include "transport/contest.h"
#include "transport/convert.h"
#include "transport/endpoint.h"
#include "transport/entity.h"
#include "transport/ownership.h"
#include "transport/qos.h"
#include "transport/run_member.h"
#include "transport/validate.h"

namespace uavmec::learner {
namespace {

using process::ExitError;
using transport::Ownership;
using SenderKey = std::pair<std::uint32_t, std::uint32_t>;  // (group, uav)

// How long a starting learner listens for another learner of the same run before it speaks.
constexpr std::int64_t kOtherLearnerProbeNs = 1'500'000'000;
// A learner that has not updated for this long publishes its current weights again.
constexpr double kRepublishWeightsS = 2;
// The status topic's cadence (best-effort: workers read the finished flag and the missing senders
// from it).
constexpr double kStatusEveryS = 0.25;
// How long a finished learner keeps saying so, so that every worker hears it.
constexpr int kFinishedAnnouncements = 20;
constexpr dds_duration_t kFinishedAnnouncementGap = DDS_MSECS(100);
constexpr dds_duration_t kDataWait = DDS_MSECS(20);

// Random per process start, never 0 (0 reads as "none" in a zeroed sample).
std::uint64_t NewIncarnation() {
  std::random_device rd;
  std::uint64_t x = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  x ^= static_cast<std::uint64_t>(::getpid()) * 0x9e3779b97f4a7c15ull;
  return x == 0 ? 1 : x;
}

// The learner's topics: trajectories and expert samples in (each validated, owned by its first
// writer, sequence-checked), RunInfo, weights and status out. A stream with two writers at once is
// contested (transport/contest.h): the run's RunInfo too, read back to see who else claims this
// learner's incarnation, and the run's weights when another learner incarnation speaks for them.
class DdsFeed : public LearnerFeed {
 public:
  DdsFeed(const LearnerOptions& o, const DriverHooks& hooks)
      : o_(o),
        cfg_(o.config),
        params_(config::ToSimParams(cfg_)),
        hooks_(hooks),
        session_(cfg_.run().name(), o.domain),
        other_status_reader_(session_.subscriber()),
        run_info_reader_(session_.subscriber()),
        run_info_writer_(session_.publisher()),
        status_writer_(session_.publisher()),
        trajectory_reader_(session_.subscriber()),
        expert_reader_(session_.subscriber()),
        ledger_(cfg_.run().on_contested() == config::Run::STOP, cfg_.run().contest_grace_s()),
        process_id_(transport::ProcessId("learner")),
        incarnation_(NewIncarnation()) {
    // One publisher per UAV in that UAV's partition: a worker's weights reader (in its own UAV's
    // partition) is matched by its UAV's writer alone, so no other UAV's weights reach it.
    weights_publishers_.reserve(params_.num_uavs);
    weights_writers_.reserve(params_.num_uavs);
    for (int u = 0; u < params_.num_uavs; ++u) {
      weights_publishers_.emplace_back(session_.participant(),
                                       transport::UavPartition(cfg_.run().name(), u));
      weights_writers_.emplace_back(weights_publishers_.back());
    }
  }

  void Start(rl::LearnerCore& core, std::int64_t resumed_version) override {
    core_ = &core;
    resumed_version_ = resumed_version;
    RefuseIfAnotherLearner();
  }

  void Begin(rl::LearnerCore& core) override {
    PublishRunInfo();
    for (int u = 0; u < core.num_uavs(); ++u) PublishWeights(u);
    Log("incarnation {} ({})", transport::IncarnationText(incarnation_), process_id_);
    last_status_ns_ = last_weights_ns_ = MonotonicNs();
  }

  void Gather(rl::LearnerCore&) override {
    trajectory_reader_.WaitForData(kDataWait);
    TakeExpert();
    TakeTrajectories();
    TakeRunInfo();
  }

  std::string StopBecause() const override { return ledger_.StopBecause(); }

  bool CanIdle() const override { return true; }

  bool ReadyToUpdate(const rl::LearnerCore& core) const override {
    return !core.NeedsExpert() || core.ExpertBufferFull();
  }

  void Updated(rl::LearnerCore& core, bool updated) override {
    if (!updated) return;
    for (int u = 0; u < core.num_uavs(); ++u) PublishWeights(u);
  }

  void AfterRound(rl::LearnerCore& core, double idle_s) override {
    if (SecondsSince(last_status_ns_) > kStatusEveryS) {
      WarnAboutOtherLearners();
      PublishStatus(false);
      last_status_ns_ = MonotonicNs();
    }
    // Weights that a worker lost (a sample pushed out of its reader's cache by a flood, a
    // delivery lost over a cut) would leave it waiting forever: while nothing moves, the
    // current version is published again (a worker ignores a version it already holds).
    if (idle_s >= kRepublishWeightsS && SecondsSince(last_weights_ns_) >= kRepublishWeightsS) {
      for (int u = 0; u < core.num_uavs(); ++u) PublishWeights(u);
      last_weights_ns_ = MonotonicNs();
    }
  }

  std::string ProgressSuffix() const override { return "  gaps " + std::to_string(gaps_); }

  // Best-effort status: say "finished" for a while so every worker hears it. What still arrives
  // is taken and dropped meanwhile: a reader left full of samples (a writer that goes on, such as
  // a stranger's) did not let go at deletion (Cyclone 0.10.2 blocked in dds_delete).
  void Finished(rl::LearnerCore&) override {
    for (int i = 0; i < kFinishedAnnouncements; ++i) {
      PublishStatus(true);
      dds_sleepfor(kFinishedAnnouncementGap);
      DiscardInbound();
    }
  }

  void AddToSummary(eval::Json* json) const override {
    eval::Json& j = *json;
    j.Key("incarnation").Str(transport::IncarnationText(incarnation_));
    j.Key("accepted").Int(accepted_);
    j.Key("fragment_gaps").Int(gaps_).Key("expert_samples").Int(expert_received_);
    j.Key("senders").BeginArray();
    for (const auto& [key, st] : senders_) {
      j.BeginObject().Key("group").Int(key.first).Key("uav").Int(key.second);
      j.Key("last_seq").Int(st.last()).Key("accepted").Int(Count(accepted_by_sender_, key));
      j.Key("fallback_slots").Int(Count(fallback_by_sender_, key)).EndObject();
    }
    j.EndArray();
    j.Key("on_contested").Str(config::Run::OnContested_Name(cfg_.run().on_contested()));
    j.Key("contested").BeginArray();
    for (const transport::Stream& stream : ledger_.contested()) {
      j.BeginObject().Key("stream").Str(stream.Text());
      j.Key("description").Str(ledger_.Describe(stream));
      j.Key("writers").BeginArray();
      for (const auto& w : ledger_.WritersOf(stream)) {
        j.BeginObject().Key("participant").Str(w.name.participant);
        j.Key("process").Str(w.name.process).Key("sent").Int(w.sent).Key("used").Int(w.used);
        j.EndObject();
      }
      j.EndArray().EndObject();
    }
    j.EndArray();
  }

 private:
  // Records a contest the first time `stream` has it, and says so once.
  void Contest(const transport::Stream& stream, const std::string& note = "") {
    if (!ledger_.MarkContested(stream, note)) return;
    const bool stop = ledger_.stops();
    spdlog::error("contested stream {}: {} ({})", stream.Text(), ledger_.Describe(stream),
                  stop ? "run.on_contested STOP: stopping before the next update"
                       : "run.on_contested FLAG: going on with the first writer's samples; the "
                         "run is not reproducible");
  }
  static std::int64_t Count(const std::map<SenderKey, std::int64_t>& m, const SenderKey& key) {
    const auto it = m.find(key);
    return it == m.end() ? 0 : it->second;
  }

  // Information for the operator; --quiet keeps only warnings and errors.
  template <typename... A>
  void Log(fmt::format_string<A...> format, A&&... args) {
    if (!o_.quiet) spdlog::info(format, std::forward<A>(args)...);
  }

  // Counts a drop and logs it once per (cause, sender).
  void Drop(const std::string& cause, const std::string& sender, const std::string& detail) {
    core_->CountDrop(cause);
    if (logged_.insert(cause + "|" + sender).second) {
      spdlog::warn("dropped {} sample from {}: {} (logged once per cause and sender)", cause,
                   sender, detail);
    }
  }

  // Why the run is off the bit-reproducible path ("" while it is on it).
  std::string NotReproducibleBecause(const rl::LearnerCore& core) const override {
    if (ledger_.any()) return "contested stream(s): " + ledger_.ContestedList();
    if (!cfg_.run().sync()) return "async mode";
    if (core.fallback_slots() > 0) {
      return std::to_string(core.fallback_slots()) +
             " slot(s) played on a fallback peer position (a UavState arrived late)";
    }
    return "";
  }

  // What the next update waits for, in words: the expert buffer, or (sync) the missing senders
  // of the batch it needs.
  std::string WaitingFor(const rl::LearnerCore& core) const override {
    if (core.NeedsExpert() && !core.ExpertBufferFull()) {
      const rl::ExpertFill fill = core.expert_fill();
      return "the expert buffer: " + std::to_string(fill.samples) + " / " +
             std::to_string(fill.capacity) + " samples (from uavmec_expert)";
    }
    if (!cfg_.run().sync()) return "trajectories (async: any batch)";
    const auto missing = core.MissingSenders();
    std::string s = "batch " + std::to_string(core.NeededBatch()) + " from";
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
    const std::int64_t until = MonotonicNs() + kOtherLearnerProbeNs;
    while (MonotonicNs() < until && !hooks_.StopRequested()) {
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

  // A learner that started at the same moment (both probes came up empty) shows up here: the
  // run's weights then have two sources, a contest.
  void WarnAboutOtherLearners() {
    TakeOtherStatus();
    for (const auto& [id, version] : others_) {
      if (warned_others_.insert(id).second) {
        spdlog::warn(
            "another learner speaks for run '{}': {} at version {}; workers follow the first one "
            "they joined",
            cfg_.run().name(), id, version);
        Contest(transport::Stream{"PolicyWeights"},
                "a second learner speaks for the run's weights: " + id + " at version " +
                    std::to_string(version) + ", beside this one, " + process_id_ +
                    " (incarnation " + transport::IncarnationText(incarnation_) + ")");
      }
    }
  }

  // The run's RunInfo as the others read it: a sample of another writer that claims this
  // learner's incarnation is a forgery that the workers and the expert may take for this one's.
  void TakeRunInfo() {
    const dds_instance_handle_t mine = run_info_writer_.instance_handle();
    run_info_reader_.Take([&](const uavmec_RunInfo& s, const dds_sample_info_t& info) {
      if (!info.valid_data || s.incarnation != incarnation_) return;
      const transport::Stream stream{"RunInfo"};
      ledger_.Count(stream, run_info_reader_.handle(), info.publication_handle,
                    info.publication_handle == mine);
      if (info.publication_handle != mine) Contest(stream);
    });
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
    info->actor_kind = static_cast<std::uint32_t>(core_->algorithm().actor_kind());
    const rl::ActorWeights w = core_->Weights(0);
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
    const rl::ActorWeights w = core_->Weights(uav);
    uavmec_PolicyWeights sample;
    std::memset(&sample, 0, sizeof sample);
    transport::WeightsScratch keep;
    transport::BindWeights(w, &keep, &sample);
    sample.incarnation = incarnation_;
    weights_writers_[uav].Write(sample);
  }

  void PublishStatus(bool finished) {
    uavmec_LearnerStatus s;
    std::memset(&s, 0, sizeof s);
    transport::CopyString(s.process_id, sizeof s.process_id, process_id_);
    transport::CopyString(s.run_id, sizeof s.run_id, cfg_.run().name());
    s.incarnation = incarnation_;
    s.version = static_cast<std::uint32_t>(core_->min_version());
    s.episodes = static_cast<std::uint32_t>(core_->episodes());
    s.env_steps = static_cast<std::uint64_t>(core_->env_steps());
    s.trajectories = static_cast<std::uint32_t>(accepted_);
    s.expert_full = core_->ExpertBufferFull();
    const rl::ExpertFill fill = core_->expert_fill();
    s.expert_samples = static_cast<std::uint32_t>(fill.samples);
    s.expert_capacity = static_cast<std::uint32_t>(fill.capacity);
    for (const std::string& cause : transport::FillDropCounters(core_->drops(), &s)) {
      if (logged_.insert("unknown cause|" + cause).second) {
        spdlog::warn(
            "drop cause '{}' (from the checkpoint) has no LearnerStatus field; see "
            "learner_summary.json",
            cause);
      }
    }
    s.policy_lag_mean = static_cast<float>(core_->last_policy_lag_mean());
    s.policy_lag_max = static_cast<std::uint32_t>(core_->last_policy_lag_max());
    s.fragment_gaps = static_cast<std::uint32_t>(gaps_);
    s.fallback_slots = static_cast<std::uint32_t>(core_->fallback_slots());
    s.reproducible = NotReproducibleBecause(*core_).empty();
    transport::CopyString(s.contested, sizeof s.contested, ledger_.ContestedList());
    s.finished = finished;
    // A learner that waits for the expert needs no particular batch yet.
    const bool expert_first = core_->NeedsExpert() && !core_->ExpertBufferFull();
    s.waiting_batch = expert_first ? -1 : core_->NeededBatch();
    std::vector<std::uint32_t> missing;
    if (!expert_first && !finished) {
      for (const auto& [g, u] : core_->MissingSenders()) {
        missing.push_back(static_cast<std::uint32_t>(g * core_->num_uavs() + u));
      }
    }
    transport::BindSequence(&s.missing, missing, uavmec_kMaxSenders, "missing");
    transport::CopyString(s.waiting_for, sizeof s.waiting_for, finished ? "" : WaitingFor(*core_));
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
      const transport::SampleCheck check = transport::CheckExpertSamples(s, dims_, obs_bounds_);
      if (!check.ok())
        return Drop(std::string("expert_") + transport::RejectCauseName(check.cause()), sender,
                    check.message());
      const transport::Stream stream{"ExpertSamples", -1, s.uav};
      const Ownership owner =
          expert_owner_.Check(s.uav, info.publication_handle, expert_reader_.handle());
      if (owner == Ownership::kTakeover) ledger_.OwnerChanged(stream);
      if (owner == Ownership::kImpostor) {
        ledger_.Count(stream, expert_reader_.handle(), info.publication_handle, false);
        if (ledger_.SecondWriter(stream)) Contest(stream);
        return Drop("expert_impostor", sender, "a second expert writer while the first is there");
      }
      const std::string cause = core_->AddExpertSamples(transport::ToExpertSamples(s));
      ledger_.Count(stream, expert_reader_.handle(), info.publication_handle, cause.empty());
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
      const bool used = AcceptTrajectory(s, info, sender);
      ledger_.Count(transport::Stream{"Trajectory", s.group, s.uav}, trajectory_reader_.handle(),
                    info.publication_handle, used);
    });
  }

  // Whether the core took the trajectory of a real sender; every refusal is counted by cause.
  bool AcceptTrajectory(const uavmec_Trajectory& s, const dds_sample_info_t& info,
                        const std::string& sender) {
    // One writer speaks for a (group, uav) while it is there (transport/ownership.h).
    const SenderKey key{s.group, s.uav};
    switch (trajectory_owner_.Check(key, info.publication_handle, trajectory_reader_.handle())) {
      case Ownership::kImpostor:
        if (ledger_.SecondWriter(transport::Stream{"Trajectory", s.group, s.uav})) {
          Contest(transport::Stream{"Trajectory", s.group, s.uav});
        }
        Drop("impostor", sender, "a second writer for this (group, uav) while the first is there");
        return false;
      case Ownership::kTakeover:
        Log("a new writer took over {} (the previous one is gone)", sender);
        ledger_.OwnerChanged(transport::Stream{"Trajectory", s.group, s.uav});
        senders_[key] = FragmentSequence{};
        break;
      case Ownership::kOwner:
        break;
    }
    // Sequence next, on every message of the sender, so a gap means a message that never
    // arrived, not one that arrived malformed. A re-sent batch fills its gap.
    FragmentSequence& st = senders_[key];
    if (st.Seen(s.fragment_seq)) {
      Drop("duplicate", sender, "fragment_seq " + std::to_string(s.fragment_seq));
      return false;
    }
    gaps_ = std::max<std::int64_t>(0, gaps_ + st.Take(s.fragment_seq));
    const transport::SampleCheck check = transport::CheckTrajectory(s, dims_, obs_bounds_);
    if (!check.ok()) {
      Drop(transport::RejectCauseName(check.cause()), sender, check.message());
      return false;
    }
    rl::Trajectory t = transport::ToTrajectory(s, params_.slots);
    const std::string cause = core_->AddTrajectory(std::move(t));
    if (!cause.empty()) {
      if (logged_.insert(cause + "|" + sender).second) {
        spdlog::warn("dropped {} trajectory from {} (version {})", cause, sender, s.policy_version);
      }
      return false;
    }
    ++accepted_;
    ++accepted_by_sender_[key];
    fallback_by_sender_[key] += s.fallback_slots;
    return true;
  }

  LearnerOptions o_;
  config::RunConfig cfg_;
  sim::SimParams params_;
  rl::LearnerCore* core_ = nullptr;  // the driver's, from Start on
  const DriverHooks hooks_;          // the driver's, for the stop check of the start-up probe
  transport::RunSession session_;
  // Created before this learner's own status writer, so it only ever hears others (and itself,
  // told apart by incarnation).
  transport::Reader<uavmec_LearnerStatus> other_status_reader_;
  transport::Reader<uavmec_RunInfo> run_info_reader_;  // this learner's own and any forgery
  transport::Writer<uavmec_RunInfo> run_info_writer_;
  std::vector<transport::Publisher> weights_publishers_;  // by uav, in UavPartition
  std::vector<transport::Writer<uavmec_PolicyWeights>> weights_writers_;
  transport::Writer<uavmec_LearnerStatus> status_writer_;
  transport::Reader<uavmec_Trajectory> trajectory_reader_;
  transport::Reader<uavmec_ExpertSamples> expert_reader_;
  transport::WriterOwnership<SenderKey> trajectory_owner_;
  transport::WriterOwnership<std::uint32_t> expert_owner_;
  transport::RunDims dims_;
  const transport::ObservationBounds obs_bounds_ = sim::ObservationBounds(params_);
  transport::ContestLedger ledger_;
  std::string process_id_;
  const std::uint64_t incarnation_;
  std::int64_t resumed_version_ = -1;
  std::map<std::string, std::int64_t> others_;  // other live learners of this run: id -> version
  std::set<std::string> warned_others_;
  std::map<SenderKey, FragmentSequence> senders_;
  std::map<SenderKey, std::int64_t> accepted_by_sender_, fallback_by_sender_;
  std::set<std::string> logged_;
  std::int64_t gaps_ = 0, accepted_ = 0, expert_received_ = 0;
  std::int64_t last_status_ns_ = 0, last_weights_ns_ = 0;
};

}  // namespace

int RunDds(const LearnerOptions& options, const DriverHooks& hooks) {
  DdsFeed feed(options, hooks);
  RunDriver driver(options, hooks);
  return driver.Run(feed);
}

}  // namespace uavmec::learner
