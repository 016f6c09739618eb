// The rollout worker's port to the learners of its run (docs/architecture.md, "The worker's
// ports"): the learners that announced themselves, this UAV's weights, the followed learner's
// status, and the worker's own trajectories and status going the other way. The batch loop
// (worker.h) knows nothing else of the transport: DdsLearnerLink (dds_links.h) carries this over
// RunInfo, PolicyWeights, LearnerStatus, Trajectory and WorkerStatus, and the unit tests drive the
// loop through a fake.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "rl/actor.h"
#include "rl/trajectory.h"
#include "rollout_worker/weights_follower.h"

namespace uavmec::worker {

// What the worker says about itself (the WorkerStatus topic's contents).
struct WorkerReport {
  std::uint32_t episode = 0;      // replica 0's episode id of the batch played last
  std::int64_t version = 0;       // the weights version in use
  std::int64_t timeouts = 0;      // peer waits that fell back on a last known position
  std::int64_t batches = 0;       // batches played
  std::uint64_t incarnation = 0;  // the learner followed
  std::string waiting_for;        // "" while it works
};

class LearnerLink {
 public:
  virtual ~LearnerLink() = default;

  // Calls on_learner once for each learner announced since the last call whose announcement
  // passed the link's checks for this run (protocol, dimensions, the worker's config); refused
  // announcements are the link's to log.
  virtual void TakeLearners(const std::function<void(std::uint64_t incarnation,
                                                     const LearnerInfo& info)>& on_learner) = 0;
  // Calls on_weights for every weights sample of this worker's UAV that arrived since the last
  // call and passed validation; those claiming the `followed` learner come from its own writer
  // (a second writer claiming it is an impostor, dropped by the link).
  virtual void TakeWeights(std::uint64_t followed,
                           const std::function<void(std::uint64_t incarnation,
                                                    rl::ActorWeights weights)>& on_weights) = 0;
  // Blocks until weights may have arrived, at most timeout_ns.
  virtual void WaitForWeights(std::int64_t timeout_ns) = 0;

  // The learners' status: Follow picks the learner whose word counts; PollStatus takes what
  // arrived. Finished, SilentFor, WaitingBatch and MissesThisWorker are the followed learner's.
  virtual void Follow(std::uint64_t incarnation) = 0;
  virtual void PollStatus() = 0;
  virtual bool Finished() const = 0;
  // Whether the learner of `incarnation` was heard lately (transport::kLearnerHeardS).
  virtual bool Alive(std::uint64_t incarnation) const = 0;
  // Seconds since the followed learner was last heard (or since the last Rearm).
  virtual double SilentFor() const = 0;
  // Restarts the silence clock: a wait that begins now gives the learner the full timeout.
  virtual void Rearm() = 0;
  // The batch the followed learner waits for (-1: none in particular) and whether this worker's
  // trajectory of it is among the missing.
  virtual std::int64_t WaitingBatch() const = 0;
  virtual bool MissesThisWorker() const = 0;

  // Before the first batch: lets the learner's trajectory reader appear (a volatile topic loses
  // what is written before it matched).
  virtual void WaitForLearnerReader() = 0;
  // Sends a trajectory; false when the learner's reader stayed full past the back-pressure
  // timeout (nothing was sent).
  virtual bool TrySend(const rl::Trajectory& trajectory) = 0;
  virtual void PublishStatus(const WorkerReport& report) = 0;
};

}  // namespace uavmec::worker
