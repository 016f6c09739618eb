#include "rollout_worker/worker.h"

#include <spdlog/spdlog.h>

#include <utility>

#include "base/clock.h"
#include "base/incarnation.h"
#include "base/rng.h"
#include "config/config.h"
#include "process/process.h"
#include "rl/algorithm.h"
#include "rollout_worker/batch_schedule.h"

namespace uavmec::worker {

using process::ThrowIfStopped;

namespace {

// Waits are sliced so that a signal ends them within this long.
constexpr std::int64_t kWaitSliceNs = 50'000'000;

}  // namespace

// This worker's sub-area as a world of one UAV for rl::PlayRecorded: its Step publishes this
// UAV's p_{t+1} and gathers the peers' before it finishes the slot, as sim::World does in
// process.
struct Worker::OneUavWorld {
  Worker* w;
  bool Done() const { return w->sub_.Done(); }
  int slot() const { return w->sub_.slot(); }
  int num_uavs() const { return 1; }
  int replicas() const { return w->replicas_; }
  void Observe() { w->sub_.Observe(w->all_pos_.data(), w->obs_.data()); }
  void Step() {
    const std::uint32_t next = static_cast<std::uint32_t>(w->sub_.slot()) + 1;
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

Worker::Worker(const WorkerSetup& setup, const config::RunConfig& cfg, LearnerLink* learner,
               StateLink* peers)
    : setup_(setup),
      cfg_(cfg),
      params_(config::ToSimParams(cfg)),
      layout_(sim::Layout::Generate(params_)),
      groups_(cfg.run().groups()),
      sync_(cfg.run().sync()),
      sync_lag_(cfg.run().sync_lag()),
      replicas_(cfg.run().replicas()),
      seed_(cfg.run().seed()),
      learner_(learner),
      peers_(peers),
      sub_(params_, layout_, setup.uav, replicas_),
      actor_(params_.ObsDim(), params_.AllocDim(), cfg.network().hidden(), cfg.network().layers(),
             setup.actor_kind),
      recorder_(setup.uav, replicas_, params_.slots, params_.ObsDim(), params_.AllocDim()),
      exchange_(params_, setup.uav, replicas_, NsFromSeconds(cfg.run().peer_timeout_s()), peers,
                [] { ThrowIfStopped(); }),
      wait_(setup.stall_timeout_s,
            {[this] { PublishStatus(); }, [this] { return learner_->SilentFor(); }}),
      follower_(setup.learner_incarnation, setup.learner) {
  learner_->Follow(follower_.followed());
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

int Worker::Run() {
  WaitForFirstWeights();
  const std::uint32_t peers = static_cast<std::uint32_t>(params_.num_uavs - 1);
  if (peers > 0) peers_->WaitForPeers(peers);
  learner_->WaitForLearnerReader();
  std::int64_t batches = 0;
  AsyncBatchCounter async_batches;
  for (;;) {
    ThrowIfStopped();
    learner_->PollStatus();
    if (learner_->Finished()) {
      if (!setup_.quiet) spdlog::info("the learner finished; exiting after {} batches", batches);
      return process::kExitOk;
    }
    if (setup_.max_batches > 0 && batches >= setup_.max_batches) {
      if (!setup_.quiet) spdlog::info("played --max-batches {}; exiting", setup_.max_batches);
      return process::kExitOk;
    }
    std::int64_t batch = version_;  // async: the version; sync: the batch index
    if (sync_) {
      bool fresh = true;  // nothing played yet, or a new learner took over
      if (batches > 0) {
        const Wait w = WaitForVersion(VersionForNextBatch(played_batch_, sync_lag_));
        if (w == Wait::kFinished) return process::kExitOk;
        fresh = w == Wait::kNewLearner;
      }
      batch = NextSyncBatch(played_batch_, version_, fresh);
    } else if (batches > 0) {
      TakeNewestWeights();
      batch = version_;
    }
    const std::int64_t v = version_;
    const int k = sync_ ? 0 : async_batches.Next(v);
    std::int64_t first = rl::BatchFirstEpisode(batch, groups_, setup_.group, k, replicas_);
    // Async workers of one world may pick up new weights at different batches; the world's
    // uav 0 then decides the episode so that the lockstep does not fall apart.
    if (!sync_ && setup_.uav != 0) first = exchange_.LeaderEpisode(first);
    const std::int64_t start = MonotonicNs();
    const std::int64_t timeouts_before = exchange_.timeouts();
    PlayBatch(first, v, batch);
    played_batch_ = batch;
    ++batches;
    if (!setup_.quiet) {
      spdlog::info("batch {}: episodes {}..{} version {} timeouts {} ({} total) {:.0f} ms", batches,
                   first, first + replicas_ - 1, v, exchange_.timeouts() - timeouts_before,
                   exchange_.timeouts(), SecondsSince(start) * 1e3);
    }
  }
}

void Worker::TakeLearners() {
  learner_->TakeLearners([&](std::uint64_t incarnation, const LearnerInfo& info) {
    if (!follower_.Knows(incarnation)) follower_.Accept(incarnation, info);
  });
}

void Worker::TakeWeights() {
  learner_->TakeWeights(follower_.followed(), [&](std::uint64_t incarnation, rl::ActorWeights w) {
    follower_.Offer(incarnation, std::move(w));
  });
}

// The followed learner is gone (its status is not heard) and another accepted learner is alive
// and has published weights: follow that one from now on. True if it switched.
bool Worker::SwitchLearnerIfGone() {
  TakeLearners();
  learner_->PollStatus();
  const auto left = follower_.SwitchIfGone(
      [this](std::uint64_t incarnation) { return learner_->Alive(incarnation); });
  if (!left) return false;
  const std::uint64_t now = follower_.followed();
  const LearnerInfo& next = follower_.learner(now);
  if (!setup_.quiet) {
    spdlog::info("learner {} ({}) is gone; following learner {} ({}, {})",
                 follower_.learner(*left).id, IncarnationText(*left), next.id, IncarnationText(now),
                 next.resumed_version >= 0 ? "resumed from its checkpoint at version " +
                                                 std::to_string(next.resumed_version)
                                           : std::string("a fresh run"));
  }
  learner_->Follow(now);
  held_.clear();  // the new learner's batches are its own to ask for
  return true;
}

// Imports the held weights of `version` (if not those in use, unless `force`: a new learner's
// weights replace ours even at the same version); false if their shape does not fit this
// worker's networks (logged, dropped).
bool Worker::Import(std::int64_t version, bool force) {
  if (have_weights_ && version == version_ && !force) return true;
  try {
    actor_.ImportWeights(follower_.Weights(version));
  } catch (const std::invalid_argument& e) {
    logged_.Warn("weights shape", std::string("dropped PolicyWeights: ") + e.what());
    follower_.Discard(version);
    return false;
  }
  version_ = version;
  have_weights_ = true;
  return true;
}

// The newest weights received, if any could be imported.
bool Worker::ImportNewest() {
  while (const auto newest = follower_.Newest()) {
    if (Import(*newest, /*force=*/true)) return true;
  }
  return false;
}

void Worker::WaitForFirstWeights() {
  const std::int64_t since = MonotonicNs();
  for (;;) {
    TakeWeights();
    SwitchLearnerIfGone();
    if (ImportNewest()) break;
    wait_.Waiting(since, "the first weights of learner " + IncarnationText(follower_.followed()));
    learner_->WaitForWeights(kWaitSliceNs);
  }
  wait_.Done();
  if (!setup_.quiet) spdlog::info("weights version {} imported", version_);
}

// Sends again each held batch that the learner says it misses (sync mode).
void Worker::ResendMissing() {
  const std::int64_t now = MonotonicNs();
  for (Held& h : held_) {
    if (h.batch != learner_->WaitingBatch() ||
        now - h.sent_ns < NsFromSeconds(setup_.resend_after_s) || !learner_->MissesThisWorker()) {
      continue;
    }
    if (!setup_.quiet) {
      spdlog::info("the learner misses batch {} of group {} uav {}: sending it again (fragment {})",
                   h.batch, setup_.group, setup_.uav, h.trajectory.fragment_seq);
    }
    Send(h.trajectory);
    h.sent_ns = now;
  }
}

// Async mode: the newest weights, whenever they are newer (or from a new learner).
void Worker::TakeNewestWeights() {
  TakeWeights();
  const bool switched = SwitchLearnerIfGone();
  const auto newest = follower_.Newest();
  if (newest && (switched || *newest > version_)) ImportNewest();
}

// Sync mode: blocks until the weights of version `version` (or the first one above it) are
// imported: kReady. The learner cannot publish two versions past the one this worker's last
// batch feeds, and the link keeps two per uav, so the exact version is never skipped: that is
// what makes a sync run reproducible. kFinished if the learner finished meanwhile. kNewLearner
// if another learner took over (resumed from a checkpoint that may predate this worker's last
// batch, so that batch may be lost to it): its newest weights are imported, and the caller plays
// the batch that learner needs next.
Worker::Wait Worker::WaitForVersion(std::int64_t version) {
  const std::int64_t since = MonotonicNs();
  learner_->Rearm();
  for (;;) {
    TakeWeights();
    if (SwitchLearnerIfGone() && ImportNewest()) {
      if (!setup_.quiet) spdlog::info("a new learner took over at version {}", version_);
      wait_.Done();
      return Wait::kNewLearner;
    }
    const auto first = follower_.FirstAtLeast(version);
    if (first && Import(*first)) {
      wait_.Done();
      return Wait::kReady;
    }
    ThrowIfStopped();
    if (learner_->Finished()) {
      if (!setup_.quiet) spdlog::info("the learner finished; exiting");
      return Wait::kFinished;
    }
    ResendMissing();
    // The learner may be quiet (busy, cut off, restarting): waiting is the policy, not exiting.
    wait_.Waiting(since, "weights version " + std::to_string(version) + " of learner " +
                             IncarnationText(follower_.followed()));
    learner_->WaitForWeights(kWaitSliceNs);
  }
}

// Publishes this UAV's positions at the start of `slot`.
void Worker::PublishState(std::uint32_t slot) {
  for (int r = 0; r < replicas_; ++r) {
    own_pos_[2 * r] = sub_.position(r)[0];
    own_pos_[2 * r + 1] = sub_.position(r)[1];
  }
  exchange_.Publish(slot, own_pos_);
}

// Every other UAV's positions at the start of `slot` into all_pos_; a slot on which a peer fell
// back on its last known position takes the batch off the reproducible path.
void Worker::Gather(std::uint32_t slot) {
  if (!exchange_.Gather(slot, all_pos_.data())) ++recorder_.trajectory().fallback_slots;
}

void Worker::PlayBatch(std::int64_t first, std::int64_t version, std::int64_t batch) {
  for (int r = 0; r < replicas_; ++r) episode_ids_[r] = first + r;
  episode_ = static_cast<std::uint32_t>(first);
  exchange_.BeginEpisode(episode_);
  sub_.Reset(seed_, episode_ids_.data());
  Rng rng(rl::SamplingSeed(seed_, first, setup_.uav));
  actor_.set_exploration(rl::ExplorationAt(cfg_, version));
  recorder_.Begin(setup_.group, first, version, fragment_seq_);
  PublishState(0);
  Gather(0);
  OneUavWorld world{this};
  rl::Actor* actors[] = {&actor_};
  rl::PlayRecorded(world, actors, &rng, &recorder_);
  exchange_.EndEpisode();
  PublishTrajectory(batch);
  ++batches_played_;
  wait_.PublishStatus();
}

// Publishes the batch just played and holds a copy until the learner has moved past it.
void Worker::PublishTrajectory(std::int64_t batch) {
  rl::Trajectory& t = recorder_.trajectory();
  if (sync_) {
    while (!held_.empty() && held_.front().batch <= batch - 1 - sync_lag_) held_.pop_front();
    held_.push_back(Held{batch, t, MonotonicNs()});
  }
  Send(t);
  ++fragment_seq_;
}

// Back-pressure past the link's timeout (the learner's reader is full) fails a send. In sync mode
// the learner cannot move on without this batch, so it is retried (saying so); in async mode it
// is given up and the learner counts a fragment_seq gap.
void Worker::Send(const rl::Trajectory& t) {
  const std::int64_t since = MonotonicNs();
  while (!learner_->TrySend(t)) {
    ThrowIfStopped();
    learner_->PollStatus();
    if (!sync_ || learner_->Finished()) {
      spdlog::warn("Trajectory {} not sent: the learner did not keep up", t.fragment_seq);
      break;
    }
    wait_.Waiting(since, "the learner to take Trajectory " + std::to_string(t.fragment_seq) +
                             " (back-pressure)");
  }
  wait_.Done();
}

void Worker::PublishStatus() {
  WorkerReport r;
  r.episode = episode_;
  r.version = version_;
  r.timeouts = exchange_.timeouts();
  r.batches = batches_played_;
  r.incarnation = follower_.followed();
  r.waiting_for = wait_.waiting_for();
  learner_->PublishStatus(r);
}

}  // namespace uavmec::worker
