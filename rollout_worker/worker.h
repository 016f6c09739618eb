// The rollout worker (docs/architecture.md "Processes"): one UAV's sub-area stepped for E
// replicas, in lockstep with the other workers of its world, acting with the learner's latest
// weights and sending one trajectory per batch. The batch loop is its own and knows no transport:
// it talks to the learners through a LearnerLink and to its peers through a StateLink
// (DdsLearnerLink and DdsStateLink in dds_links.h; fakes in the unit tests). RunWorker
// (run_worker.h) joins a run over DDS and hands the links to it.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "config.pb.h"
#include "process/once_log.h"
#include "process/wait_policy.h"
#include "rl/actor.h"
#include "rl/rollout.h"
#include "rollout_worker/learner_link.h"
#include "rollout_worker/position_exchange.h"
#include "rollout_worker/weights_follower.h"
#include "sim/layout.h"
#include "sim/sub_area.h"

namespace uavmec::worker {

// What the worker plays, and for whom: its place in the run and what the learner it joined said.
struct WorkerSetup {
  int uav = 0;
  int group = 0;
  rl::ActorKind actor_kind = rl::ActorKind::kStochastic;  // RunInfo's: the learner's algorithm
  std::uint64_t learner_incarnation = 0;                  // the learner joined first
  LearnerInfo learner;
  double stall_timeout_s = 0;    // the learner's run.stall_timeout_s; 0: wait on
  std::int64_t max_batches = 0;  // 0: until the learner says finished
  bool quiet = false;            // no per-batch log lines
  // A batch the learner says it misses is sent again once it had this long to arrive, and no more
  // often (the learner's status is best-effort and up to 250 ms old).
  double resend_after_s = 1.5;
};

class Worker {
 public:
  // `cfg` is the worker's config with the learner's choices applied (replicas, groups, sync mode
  // and lag: transport::WithLearnersChoices). The links must outlive the worker.
  Worker(const WorkerSetup& setup, const config::RunConfig& cfg, LearnerLink* learner,
         StateLink* peers);
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  // Plays batches until the learner finishes (kExitOk) or --max-batches were played (kExitOk).
  // Throws process::Stopped on a signal and ExitError(kExitStalled) when a wait outlasts the
  // stall timeout.
  int Run();

 private:
  // A published batch, kept until the learner has moved past it: sent again if it says it
  // misses it (a cut longer than the DDS lease loses what was in flight).
  struct Held {
    std::int64_t batch = -1;
    rl::Trajectory trajectory;
    std::int64_t sent_ns = 0;
  };
  enum class Wait { kReady, kNewLearner, kFinished };
  struct OneUavWorld;

  void TakeLearners();
  void TakeWeights();
  bool SwitchLearnerIfGone();
  bool Import(std::int64_t version, bool force = false);
  bool ImportNewest();
  void WaitForFirstWeights();
  void ResendMissing();
  void TakeNewestWeights();
  Wait WaitForVersion(std::int64_t version);
  void PublishState(std::uint32_t slot);
  void Gather(std::uint32_t slot);
  void PlayBatch(std::int64_t first, std::int64_t version, std::int64_t batch);
  void PublishTrajectory(std::int64_t batch);
  void Send(const rl::Trajectory& t);
  void PublishStatus();

  const WorkerSetup setup_;
  const config::RunConfig cfg_;
  const sim::SimParams params_;
  const sim::Layout layout_;
  const int groups_;
  const bool sync_;
  const int sync_lag_;
  const int replicas_;
  const std::uint64_t seed_;
  LearnerLink* learner_;
  StateLink* peers_;

  sim::SubAreaBatch sub_;
  rl::Actor actor_;
  rl::TrajectoryRecorder recorder_;
  PositionExchange exchange_;
  process::WaitPolicy wait_;

  std::int64_t version_ = 0;
  bool have_weights_ = false;
  std::int64_t played_batch_ = -1;
  WeightsFollower follower_;
  std::deque<Held> held_;
  std::int64_t batches_played_ = 0;
  std::uint64_t fragment_seq_ = 0;
  std::uint32_t episode_ = 0;
  std::vector<double> all_pos_;  // [uav][replica][x, y]
  std::vector<double> own_pos_;
  std::vector<float> obs_, flight_, alloc_, reward_, terms_;
  std::vector<std::int64_t> episode_ids_;
  process::OnceLog logged_;
};

}  // namespace uavmec::worker
