#include "rollout_worker/worker.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "base/clock.h"
#include "base/rng.h"
#include "config/config.h"
#include "rl/actor.h"
#include "rl/algorithm.h"
#include "rl/rollout.h"
#include "rollout_worker/batch_schedule.h"
#include "rollout_worker/position_exchange.h"
#include "rollout_worker/weights_follower.h"
#include "sim/layout.h"
#include "sim/sub_area.h"
#include "transport/convert.h"
#include "transport/ownership.h"
#include "transport/validate.h"

namespace uavmec::worker {

using process::ExitError;
using process::kExitConfigMismatch;
using process::kExitOk;
using process::kExitStalled;
using process::ThrowIfStopped;
using transport::kWaitReportS;
using transport::LearnerWatch;
using transport::Ownership;
using transport::WaitForRunInfo;

namespace {

// Waits are sliced so that a signal ends them within this long.
constexpr dds_duration_t kWaitSlice = DDS_MSECS(50);
constexpr dds_duration_t kMatchTimeout = DDS_SECS(10);
constexpr dds_duration_t kMatchSettle = DDS_MSECS(300);
// While waiting, the status topic is refreshed this often.
constexpr int64_t kStatusNs = 1'000'000'000;
// A batch the learner says it misses is sent again once it had this long to arrive, and no more
// often than this (the learner's status is best-effort and up to 250 ms old).
constexpr int64_t kResendNs = 1'500'000'000;

dds_duration_t Seconds(double s) { return static_cast<dds_duration_t>(s * 1e9); }

}  // namespace

namespace {

// UavState over DDS for the position exchange: this worker's world (group) only, each state
// validated against the run's dimensions and the sender's sub-area, and from the sender's own
// writer while that writer is alive (transport/ownership.h).
class DdsStateLink : public StateLink {
 public:
  DdsStateLink(const transport::RunSession& session, const sim::SimParams& params,
               const transport::RunDims& dims, int group, int uav,
               std::function<void(const std::string&, const std::string&)> log_once)
      : params_(params),
        dims_(dims),
        group_(group),
        uav_(uav),
        log_once_(std::move(log_once)),
        reader_(session.subscriber()),
        writer_(session.publisher()) {}

  void Send(uint32_t episode, uint32_t slot, const std::vector<double>& positions) override {
    uavmec_UavState s;
    transport::BindUavState(group_, uav_, episode, slot, positions, &s);
    writer_.Write(s);
  }

  void Receive(const std::function<void(const PeerState&)>& on_state) override {
    reader_.Take([&](const uavmec_UavState& s, const dds_sample_info_t& info) {
      if (s.group != static_cast<uint32_t>(group_) || s.uav == static_cast<uint32_t>(uav_)) return;
      const sim::Bounds b =
          sim::SubAreaBounds(params_, static_cast<int>(std::min(s.uav, dims_.num_uavs - 1)));
      const transport::SampleCheck check =
          transport::CheckUavState(s, dims_, transport::Box{b.x0, b.x1, b.y0, b.y1});
      if (!check.ok()) {
        log_once_("state " + std::to_string(s.uav) + RejectCauseName(check.cause()),
                  "dropped UavState from uav " + std::to_string(s.uav) + ": " + check.message());
        return;
      }
      if (owner_.Check(s.uav, info.publication_handle, reader_.handle()) == Ownership::kImpostor) {
        log_once_("state impostor " + std::to_string(s.uav),
                  "dropped UavState for uav " + std::to_string(s.uav) +
                      " from a second writer while the first is there");
        return;
      }
      on_state(PeerState{static_cast<int>(s.uav), s.episode, s.slot, s.positions._buffer});
    });
  }

  void WaitForData(int64_t timeout_ns) override { reader_.WaitForData(timeout_ns); }

  // Waits until `peers` other workers match in both directions (a reader drops what a writer
  // sends before the reader has matched it, even when the writer already sees the reader).
  void WaitForPeers(uint32_t peers) {
    if (!writer_.WaitForMatch(kMatchTimeout, peers) ||
        !reader_.WaitForMatch(kMatchTimeout, peers)) {
      spdlog::warn("only {} / {} of the {} peer workers matched after {} s; starting anyway",
                   writer_.MatchedReaders(), reader_.MatchedWriters(), peers,
                   kMatchTimeout / DDS_NSECS_IN_SEC);
    }
  }

 private:
  const sim::SimParams& params_;
  const transport::RunDims& dims_;
  const int group_, uav_;
  std::function<void(const std::string&, const std::string&)> log_once_;
  transport::Reader<uavmec_UavState> reader_;
  transport::WriterOwnership<uint32_t> owner_;  // by peer uav
  transport::Writer<uavmec_UavState> writer_;
};

class Worker {
 public:
  Worker(const WorkerOptions& o, const config::RunConfig& cfg, const uavmec_RunInfo& info,
         const transport::RunSession& session)
      : o_(o),
        cfg_(cfg),
        params_(config::ToSimParams(cfg)),
        layout_(sim::Layout::Generate(params_)),
        dims_(transport::RunDims::FromRunInfo(info)),
        groups_(static_cast<int>(info.groups)),
        sync_(info.sync_mode),
        sync_lag_(cfg.run().sync_lag()),
        replicas_(cfg.run().replicas()),
        seed_(cfg.run().seed()),
        peer_timeout_(Seconds(cfg.run().peer_timeout_s())),
        stall_ns_(Seconds(transport::LearnerConfig(info).run().stall_timeout_s())),
        sub_(params_, layout_, o.uav, replicas_),
        actor_(params_.ObsDim(), params_.AllocDim(), cfg.network().hidden(), cfg.network().layers(),
               static_cast<rl::ActorKind>(info.actor_kind)),
        recorder_(o.uav, replicas_, params_.slots, params_.ObsDim(), params_.AllocDim()),
        run_info_reader_(session.subscriber()),
        weights_reader_(session.subscriber()),
        state_link_(
            session, params_, dims_, o.group, o.uav,
            [this](const std::string& key, const std::string& message) { LogOnce(key, message); }),
        exchange_(params_, o.uav, replicas_, peer_timeout_, &state_link_, [] { ThrowIfStopped(); }),
        trajectory_writer_(session.publisher()),
        status_writer_(session.publisher()),
        watch_(session),
        process_id_(transport::ProcessId("worker")),
        follower_(info.incarnation, LearnerOf(info)) {
    watch_.Follow(follower_.followed());
    const int n = params_.num_uavs;
    all_pos_.assign(static_cast<size_t>(n) * replicas_ * 2, 0.0);
    own_pos_.resize(2 * replicas_);
    obs_.resize(static_cast<size_t>(params_.ObsDim()) * replicas_);
    flight_.resize(2 * replicas_);
    alloc_.resize(static_cast<size_t>(params_.AllocDim()) * replicas_);
    reward_.resize(replicas_);
    terms_.resize(sim::kNumRewardTerms * replicas_);
    episode_ids_.resize(replicas_);
  }

  int Run() {
    WaitForFirstWeights();
    // Volatile topics lose what is written before a reader matched: give the group's other
    // workers and the learner a chance to appear first (the lockstep recovers if they are late).
    const uint32_t peers = static_cast<uint32_t>(params_.num_uavs - 1);
    if (peers > 0) {
      state_link_.WaitForPeers(peers);
      // The peers' own match of this worker's writer completes within milliseconds of ours;
      // without this settle time the first slot-0 state is often lost to one of them.
      dds_sleepfor(kMatchSettle);
    }
    if (!trajectory_writer_.WaitForMatch(kMatchTimeout)) {
      spdlog::warn("no Trajectory reader (learner) matched after {} s; starting anyway",
                   kMatchTimeout / DDS_NSECS_IN_SEC);
    }
    int64_t batches = 0;
    AsyncBatchCounter async_batches;
    for (;;) {
      ThrowIfStopped();
      watch_.Poll();
      if (watch_.finished()) {
        Log("the learner finished; exiting after {} batches", batches);
        return kExitOk;
      }
      if (o_.max_batches > 0 && batches >= o_.max_batches) {
        Log("played --max-batches {}; exiting", o_.max_batches);
        return kExitOk;
      }
      int64_t batch = version_;  // async: the version; sync: the batch index
      if (sync_) {
        bool fresh = true;  // nothing played yet, or a new learner took over
        if (batches > 0) {
          const Wait w = WaitForVersion(VersionForNextBatch(played_batch_, sync_lag_));
          if (w == Wait::kFinished) return kExitOk;
          fresh = w == Wait::kNewLearner;
        }
        batch = NextSyncBatch(played_batch_, version_, fresh);
      } else if (batches > 0) {
        TakeNewestWeights();
        batch = version_;
      }
      const int64_t v = version_;
      const int k = sync_ ? 0 : async_batches.Next(v);
      int64_t first = rl::BatchFirstEpisode(batch, groups_, o_.group, k, replicas_);
      // Async workers of one world may pick up new weights at different batches; the world's
      // uav 0 then decides the episode so that the lockstep does not fall apart.
      if (!sync_ && o_.uav != 0) first = exchange_.LeaderEpisode(first);
      const auto start = std::chrono::steady_clock::now();
      const int64_t timeouts_before = exchange_.timeouts();
      PlayBatch(first, v, batch);
      played_batch_ = batch;
      ++batches;
      if (!o_.quiet) {
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count();
        spdlog::info("batch {}: episodes {}..{} version {} timeouts {} ({} total) {:.0f} ms",
                     batches, first, first + replicas_ - 1, v,
                     exchange_.timeouts() - timeouts_before, exchange_.timeouts(), ms);
      }
    }
  }

 private:
  static LearnerInfo LearnerOf(const uavmec_RunInfo& info) {
    return LearnerInfo{std::string(info.learner_id), info.resumed_version};
  }
  // A published batch, kept until the learner has moved past it: sent again if it says it
  // misses it (a cut longer than the DDS lease loses what was in flight).
  struct Held {
    int64_t batch = -1;
    rl::Trajectory trajectory;
    int64_t sent_ns = 0;
  };

  template <typename... A>
  void Log(spdlog::format_string_t<A...> fmt, A&&... args) {
    if (!o_.quiet) spdlog::info(fmt, std::forward<A>(args)...);
  }

  void LogOnce(const std::string& key, const std::string& message) {
    if (logged_.insert(key).second) spdlog::warn("{} (logged once)", message);
  }

  // Takes the RunInfo of learners that appeared since: one that passes the checks (protocol,
  // dimensions, this worker's config) is a learner this worker may follow once its own is gone.
  void DrainRunInfo() {
    run_info_reader_.Take([&](const uavmec_RunInfo& info, const dds_sample_info_t&) {
      if (follower_.Knows(info.incarnation)) return;
      std::string why;
      if (info.protocol_version != uavmec_kProtocolVersion) {
        why = "protocol version " + std::to_string(info.protocol_version);
      } else if (const auto check = transport::CheckRunInfo(info); !check.ok()) {
        why = check.message();
      } else if (transport::RunDims::FromRunInfo(info).obs_dim != dims_.obs_dim ||
                 info.num_uavs != dims_.num_uavs || info.actor_kind != dims_.actor_kind ||
                 info.flight_params != dims_.flight_params ||
                 info.alloc_params != dims_.alloc_params) {
        why = "dimensions differ from this run's";
      } else {
        why = transport::ConfigMismatch(cfg_, info);
      }
      if (!why.empty()) {
        LogOnce("runinfo " + transport::IncarnationText(info.incarnation),
                "ignoring the RunInfo of learner " + std::string(info.learner_id) + " (" +
                    transport::IncarnationText(info.incarnation) + "): " + why);
        return;
      }
      follower_.Accept(info.incarnation, LearnerOf(info));
    });
  }

  // Takes every PolicyWeights sample of this uav that arrived. Each is validated in full before
  // anything held is touched, and the followed learner's must come from its one weights writer
  // (another writer claiming it is an impostor while that one is alive); the follower keeps
  // them, and another learner's newest aside until the followed one is gone.
  void DrainWeights() {
    weights_reader_.Take([&](const uavmec_PolicyWeights& w, const dds_sample_info_t& info) {
      if (w.uav != static_cast<uint32_t>(o_.uav)) return;
      const transport::SampleCheck check = transport::CheckPolicyWeights(w, dims_);
      if (!check.ok()) {
        LogOnce(std::string("weights ") + RejectCauseName(check.cause()),
                "dropped PolicyWeights v" + std::to_string(w.version) + ": " + check.message());
        return;
      }
      if (w.incarnation == follower_.followed() &&
          weights_owner_.Check(w.incarnation, info.publication_handle, weights_reader_.handle()) ==
              Ownership::kImpostor) {
        LogOnce("weights impostor", "dropped PolicyWeights v" + std::to_string(w.version) +
                                        " from a second writer claiming the learner " +
                                        transport::IncarnationText(w.incarnation) +
                                        " while its own writer is there");
        return;
      }
      follower_.Offer(w.incarnation, transport::ToWeights(w));
    });
  }

  // The followed learner is gone (its status writer is not alive) and another accepted learner
  // is alive and has published weights: follow that one from now on. True if it switched.
  bool SwitchLearnerIfGone() {
    DrainRunInfo();
    watch_.Poll();
    const auto left =
        follower_.SwitchIfGone([this](uint64_t incarnation) { return watch_.Alive(incarnation); });
    if (!left) return false;
    const uint64_t now = follower_.followed();
    const LearnerInfo& next = follower_.learner(now);
    Log("learner {} ({}) is gone; following learner {} ({}, {})", follower_.learner(*left).id,
        transport::IncarnationText(*left), next.id, transport::IncarnationText(now),
        next.resumed_version >= 0
            ? "resumed from its checkpoint at version " + std::to_string(next.resumed_version)
            : std::string("a fresh run"));
    watch_.Follow(now);
    held_.clear();  // the new learner's batches are its own to ask for
    return true;
  }

  // Imports the held weights of `version` (if not those in use, unless `force`: a new
  // learner's weights replace ours even at the same version); false if their shape does not fit
  // this worker's networks (logged, dropped).
  bool Import(int64_t version, bool force = false) {
    if (have_weights_ && version == version_ && !force) return true;
    try {
      actor_.ImportWeights(follower_.Weights(version));
    } catch (const std::invalid_argument& e) {
      LogOnce("weights shape", std::string("dropped PolicyWeights: ") + e.what());
      follower_.Discard(version);
      return false;
    }
    version_ = version;
    have_weights_ = true;
    return true;
  }

  // The newest weights received, if any could be imported.
  bool ImportNewest() {
    while (const auto newest = follower_.Newest()) {
      if (Import(*newest, /*force=*/true)) return true;
    }
    return false;
  }

  void WaitForFirstWeights() {
    const int64_t since = MonotonicNs();
    for (;;) {
      DrainWeights();
      SwitchLearnerIfGone();
      if (ImportNewest()) break;
      ThrowIfStopped();
      ReportWait(since, "the first weights of learner " +
                            transport::IncarnationText(follower_.followed()));
      weights_reader_.WaitForData(kWaitSlice);
    }
    Log("weights version {} imported", version_);
  }

  // While a wait lasts: the status topic every second, a log line every kWaitReportS, and the
  // stall policy (run.stall_timeout_s: 0 waits on).
  void ReportWait(int64_t since, const std::string& what) {
    const int64_t now = MonotonicNs();
    waiting_for_ = what;
    if (now >= next_status_ns_) {
      PublishStatus();
      next_status_ns_ = now + kStatusNs;
    }
    const double waited = (now - since) * 1e-9;
    if (waited >= kWaitReportS && now >= next_wait_log_ns_) {
      spdlog::info("waiting {:.0f} s for {} (learner last heard {:.0f} s ago)", waited, what,
                   watch_.SilentFor());
      next_wait_log_ns_ = now + Seconds(kWaitReportS);
    }
    if (stall_ns_ > 0 && now - since >= stall_ns_) {
      throw ExitError(kExitStalled, "stalled: waited " + std::to_string(static_cast<int>(waited)) +
                                        " s (run.stall_timeout_s) for " + what);
    }
  }

  // Sends again each held batch that the learner says it misses (sync mode).
  void ResendMissing() {
    const int64_t now = MonotonicNs();
    for (Held& h : held_) {
      if (h.batch != watch_.waiting_batch() || now - h.sent_ns < kResendNs ||
          !watch_.Missing(o_.group, o_.uav, dims_.num_uavs)) {
        continue;
      }
      Log("the learner misses batch {} of group {} uav {}: sending it again (fragment {})", h.batch,
          o_.group, o_.uav, h.trajectory.fragment_seq);
      Send(h.trajectory);
      h.sent_ns = now;
    }
  }

  // Async mode: the newest weights, whenever they are newer (or from a new learner).
  void TakeNewestWeights() {
    DrainWeights();
    const bool switched = SwitchLearnerIfGone();
    const auto newest = follower_.Newest();
    if (newest && (switched || *newest > version_)) ImportNewest();
  }

  // Sync mode: blocks until the weights of version `version` (or the first one above it) are
  // imported: kReady. The learner cannot publish two versions past the one this worker's last
  // batch feeds, and the reader keeps two per uav, so the exact version is never skipped: that is
  // what makes a sync run reproducible. kFinished if the learner finished meanwhile. kNewLearner
  // if another learner took over (resumed from a checkpoint that may predate this worker's last
  // batch, so that batch may be lost to it): its newest weights are imported, and the caller plays
  // the batch that learner needs next.
  enum class Wait { kReady, kNewLearner, kFinished };
  Wait WaitForVersion(int64_t version) {
    const int64_t since = MonotonicNs();
    watch_.Rearm();
    for (;;) {
      DrainWeights();
      if (SwitchLearnerIfGone() && ImportNewest()) {
        Log("a new learner took over at version {}", version_);
        return Wait::kNewLearner;
      }
      const auto first = follower_.FirstAtLeast(version);
      if (first && Import(*first)) {
        waiting_for_.clear();
        return Wait::kReady;
      }
      ThrowIfStopped();
      if (watch_.finished()) {
        Log("the learner finished; exiting");
        return Wait::kFinished;
      }
      ResendMissing();
      // The learner may be quiet (busy, cut off, restarting): waiting is the policy, not exiting.
      ReportWait(since, "weights version " + std::to_string(version) + " of learner " +
                            transport::IncarnationText(follower_.followed()));
      weights_reader_.WaitForData(kWaitSlice);
    }
  }

  // This worker's sub-area as a world of one UAV for rl::PlayRecorded: its Step publishes this
  // UAV's p_{t+1} and gathers the peers' before it finishes the slot, as sim::World does in
  // process.
  struct OneUavWorld {
    Worker* w;
    bool Done() const { return w->sub_.Done(); }
    int slot() const { return w->sub_.slot(); }
    int num_uavs() const { return 1; }
    int replicas() const { return w->replicas_; }
    void Observe() { w->sub_.Observe(w->all_pos_.data(), w->obs_.data()); }
    void Step() {
      const uint32_t next = static_cast<uint32_t>(w->sub_.slot()) + 1;
      w->sub_.Step(w->flight_.data(), w->alloc_.data());
      w->PublishState(next);
      w->Gather(next);
      w->sub_.FinishSlot(w->all_pos_.data(), w->reward_.data(), w->terms_.data());
    }
    float* obs(int) { return w->obs_.data(); }
    float* a1(int) { return w->flight_.data(); }
    float* a2(int) { return w->alloc_.data(); }
    const float* reward(int) const { return w->reward_.data(); }
    const float* terms(int) const { return w->terms_.data(); }
    sim::SubAreaBatch& sub(int) { return w->sub_; }
  };

  // Publishes this UAV's positions at the start of `slot`.
  void PublishState(uint32_t slot) {
    for (int r = 0; r < replicas_; ++r) {
      own_pos_[2 * r] = sub_.position(r)[0];
      own_pos_[2 * r + 1] = sub_.position(r)[1];
    }
    exchange_.Publish(slot, own_pos_);
  }

  // Every other UAV's positions at the start of `slot` into all_pos_; a slot on which a peer
  // fell back on its last known position takes the batch off the reproducible path.
  void Gather(uint32_t slot) {
    if (!exchange_.Gather(slot, all_pos_.data())) ++recorder_.trajectory().fallback_slots;
  }

  void PlayBatch(int64_t first, int64_t version, int64_t batch) {
    for (int r = 0; r < replicas_; ++r) episode_ids_[r] = first + r;
    episode_ = static_cast<uint32_t>(first);
    exchange_.BeginEpisode(episode_);
    sub_.Reset(seed_, episode_ids_.data());
    Rng rng(rl::SamplingSeed(seed_, first, o_.uav));
    actor_.set_exploration(rl::ExplorationAt(cfg_, version));
    recorder_.Begin(o_.group, first, version, fragment_seq_);
    PublishState(0);
    Gather(0);
    OneUavWorld world{this};
    rl::Actor* actors[] = {&actor_};
    rl::PlayRecorded(world, actors, &rng, &recorder_);
    exchange_.EndEpisode();
    PublishTrajectory(batch);
    ++batches_played_;
    PublishStatus();
  }

  // Publishes the batch just played and holds a copy until the learner has moved past it.
  void PublishTrajectory(int64_t batch) {
    rl::Trajectory& t = recorder_.trajectory();
    if (sync_) {
      while (!held_.empty() && held_.front().batch <= batch - 1 - sync_lag_) held_.pop_front();
      held_.push_back(Held{batch, t, MonotonicNs()});
    }
    Send(t);
    ++fragment_seq_;
  }

  void Send(const rl::Trajectory& t) {
    uavmec_Trajectory s;
    transport::TrajectoryScratch keep;
    transport::BindTrajectory(t, o_.run, &keep, &s);
    // Back-pressure past kMaxBlockingTime (the learner's reader is full) fails a write. In sync
    // mode the learner cannot move on without this batch, so it is retried (saying so); in async
    // mode it is given up and the learner counts a fragment_seq gap.
    const int64_t since = MonotonicNs();
    while (!trajectory_writer_.TryWrite(s)) {
      ThrowIfStopped();
      watch_.Poll();
      if (!sync_ || watch_.finished()) {
        spdlog::warn("Trajectory {} not sent: the learner did not keep up", t.fragment_seq);
        break;
      }
      ReportWait(since, "the learner to take Trajectory " + std::to_string(t.fragment_seq) +
                            " (back-pressure)");
    }
    waiting_for_.clear();
  }

  void PublishStatus() {
    uavmec_WorkerStatus s;
    std::memset(&s, 0, sizeof s);
    transport::CopyString(s.process_id, sizeof s.process_id, process_id_);
    transport::CopyString(s.run_id, sizeof s.run_id, o_.run);
    s.group = o_.group;
    s.uav = o_.uav;
    s.episode = episode_;
    s.version = static_cast<uint32_t>(version_);
    s.timeouts = static_cast<uint32_t>(exchange_.timeouts());
    s.batches = static_cast<uint32_t>(batches_played_);
    s.incarnation = follower_.followed();
    transport::CopyString(s.waiting_for, sizeof s.waiting_for, waiting_for_);
    status_writer_.Write(s);
  }

  const WorkerOptions& o_;
  config::RunConfig cfg_;
  const sim::SimParams params_;
  const sim::Layout layout_;
  const transport::RunDims dims_;
  const int groups_;
  const bool sync_;
  const int sync_lag_;
  const int replicas_;
  const uint64_t seed_;
  const dds_duration_t peer_timeout_;
  const int64_t stall_ns_;  // run.stall_timeout_s of the learner's config; 0: wait on

  sim::SubAreaBatch sub_;
  rl::Actor actor_;
  rl::TrajectoryRecorder recorder_;
  transport::Reader<uavmec_RunInfo> run_info_reader_;
  transport::Reader<uavmec_PolicyWeights> weights_reader_;
  transport::WriterOwnership<uint64_t> weights_owner_;  // by learner incarnation
  DdsStateLink state_link_;
  PositionExchange exchange_;
  transport::Writer<uavmec_Trajectory> trajectory_writer_;
  transport::Writer<uavmec_WorkerStatus> status_writer_;
  LearnerWatch watch_;
  std::string process_id_;

  int64_t version_ = 0;
  bool have_weights_ = false;
  int64_t played_batch_ = -1;
  WeightsFollower follower_;
  std::deque<Held> held_;
  int64_t batches_played_ = 0;
  std::string waiting_for_;
  int64_t next_status_ns_ = 0, next_wait_log_ns_ = 0;
  uint64_t fragment_seq_ = 0;
  uint32_t episode_ = 0;
  std::vector<double> all_pos_;  // [uav][replica][x, y]
  std::vector<double> own_pos_;
  std::vector<float> obs_, flight_, alloc_, reward_, terms_;
  std::vector<int64_t> episode_ids_;
  std::set<std::string> logged_;
};

}  // namespace

int RunWorker(const WorkerOptions& o) {
  config::RunConfig cfg = config::LoadConfigFile(o.config_path);
  if (o.replicas > 0) cfg.mutable_run()->set_replicas(o.replicas);
  if (o.seed) cfg.mutable_run()->set_seed(*o.seed);
  cfg.mutable_run()->set_name(o.run);
  config::ValidateConfig(cfg);

  transport::RunSession session(o.run, o.domain);
  spdlog::info("uavmec_worker: uav {} group {} replicas {} run '{}' domain {}", o.uav, o.group,
               cfg.run().replicas(), o.run, o.domain);
  const auto info =
      WaitForRunInfo(session, o.run, o.domain, o.learner_timeout_s, [&](const uavmec_RunInfo& i) {
        return transport::ConfigMismatch(transport::WithLearnersChoices(cfg, i), i);
      });
  cfg = transport::WithLearnersChoices(cfg, *info);
  if (o.uav < 0 || static_cast<uint32_t>(o.uav) >= info->num_uavs) {
    throw ExitError(kExitConfigMismatch, "--uav " + std::to_string(o.uav) + " is not below the " +
                                             std::to_string(info->num_uavs) + " UAVs of the run");
  }
  if (o.group < 0 || static_cast<uint32_t>(o.group) >= info->groups) {
    throw ExitError(kExitConfigMismatch, "--group " + std::to_string(o.group) +
                                             " is not below the run's " +
                                             std::to_string(info->groups) + " groups");
  }
  Worker worker(o, cfg, *info, session);
  return worker.Run();
}

}  // namespace uavmec::worker
