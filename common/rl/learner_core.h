// The learning core of the learner process: takes trajectory batches and expert samples (plain
// structs that mirror the DDS types), runs the run's algorithm (algorithm.h) on each round of
// complete batches, and hands out versioned actor weights. It knows nothing of DDS: the learner
// process feeds it from topics, the in-process driver and the tests feed it directly.
//
// What the core owns, the same for every algorithm:
// - admission: a trajectory's sender, dimensions and policy version are checked, and it is
//   dropped with a cause ("uav", "group", "dims", "future", "stale", "duplicate") or kept;
// - batch order: an agent updates on run.groups x run.replicas episodes of each UAV it serves,
//   assembled in a fixed order (sync: the batch whose index is the agent's version, then group
//   and uav; async: oldest policy version first) so the result does not depend on arrival order;
// - the sync barrier (run.sync): no agent updates before every agent's batch is complete, so all
//   UAVs' versions advance together and a restarted worker catches up at the next barrier; an
//   algorithm that joins worlds (MAPPO) updates every agent together in async mode too, on whole
//   worlds only;
// - versions, counters, drops and the thread fan-out of the agents' updates.
// Agents: one per UAV (the paper's default), or one shared by all UAVs with
// network.share_parameters.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "base/rng.h"
#include "checkpoint.pb.h"
#include "config.pb.h"
#include "rl/algorithm.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

class LearnerCore {
 public:
  // The algorithm is the config's run.algorithm.
  explicit LearnerCore(const config::RunConfig& config, int num_threads = 2);
  ~LearnerCore();

  const config::RunConfig& config() const { return config_; }
  std::string algorithm_name() const { return AlgorithmName(config_.run().algorithm()); }
  const Algorithm& algorithm() const { return *algorithm_; }
  Algorithm& algorithm() { return *algorithm_; }
  int num_uavs() const { return layout_.num_uavs; }
  int obs_dim() const { return layout_.obs_dim; }
  int alloc_dim() const { return layout_.alloc_dim; }

  // Accepts a trajectory into its agent's pending batch, or drops it and returns the cause
  // ("dims", "uav", "group", "stale", "future", "duplicate"), counted in drops(). Dimensions are
  // checked here too, so a caller that forgot to validate cannot corrupt a batch.
  std::string AddTrajectory(Trajectory trajectory);
  // Adds expert pairs to the agent of s.uav; returns a drop cause or "". A set that does not fit
  // in a full buffer is dropped as "expert_overflow"; part of one that fits is kept.
  std::string AddExpertSamples(const ExpertSamples& s);
  bool NeedsExpert() const { return algorithm_->needs_expert(); }
  bool ExpertBufferFull() const { return algorithm_->expert_ready(); }
  ExpertFill expert_fill() const { return algorithm_->expert_fill(); }

  // Sync mode: the batch index the next round needs (every agent's version, which move
  // together) and the senders, as (group, uav), whose trajectory of it is not pending; async
  // mode: -1 and none (any batch will do).
  std::int64_t NeededBatch() const;
  std::vector<std::pair<int, int>> MissingSenders() const;
  // Slots of accepted trajectories that were played on a fallback peer position, over the run
  // (checkpointed): while 0, a sync run is on the bit-reproducible path.
  std::int64_t fallback_slots() const { return fallback_slots_; }

  // Runs the update of every agent whose batch is complete (all at once in sync mode or for an
  // algorithm that joins worlds). Returns the stats of those updated, in agent order (empty when
  // none was ready).
  std::vector<UpdateStats> UpdateReady();

  // Current weights for `uav` (with sharing, the shared agent's, under that uav).
  ActorWeights Weights(int uav) const;
  // An actor of the run's kind and sizes holding Weights(uav): what a worker or an evaluator plays.
  std::unique_ptr<Actor> NewActor(int uav) const;
  std::int64_t version(int uav) const { return versions_.at(layout_.AgentOf(uav)); }
  std::int64_t min_version() const;

  std::int64_t episodes() const { return episodes_; }
  std::int64_t env_steps() const { return env_steps_; }
  std::int64_t updates() const { return updates_; }
  const std::map<std::string, std::int64_t>& drops() const { return drops_; }
  void CountDrop(const std::string& cause) { ++drops_[cause]; }
  // Per-episode figures of the trajectories consumed by the last UpdateReady, summed over UAVs
  // per episode and averaged over episodes: kNumEpisodeFields values.
  const std::vector<double>& last_episode_means() const { return last_episode_means_; }
  // Policy lag of the trajectories the last UpdateReady consumed: the agent's version before
  // that update minus the version that played each (mean and max; 0 before any update).
  double last_policy_lag_mean() const { return last_lag_mean_; }
  std::int64_t last_policy_lag_max() const { return last_lag_max_; }
  // Seconds the last UpdateReady spent in the algorithm's update (the learning itself, without
  // waiting for data), on the monotonic clock: what the learner costs per sample.
  double last_update_s() const { return last_update_s_; }

  checkpoint::Checkpoint ToCheckpoint() const;
  // Restores everything a checkpoint holds; throws std::invalid_argument naming what does not
  // match this core's config and algorithm.
  void Restore(const checkpoint::Checkpoint& ckpt);

 private:
  // The agents that update now, with their batch at the front of pending_ (empty: none).
  std::vector<int> SelectRound();
  std::vector<int> SelectWholeWorlds();
  void RunParallel(int count, const std::function<void(int)>& task) const;

  config::RunConfig config_;
  AgentLayout layout_;
  int num_threads_;
  std::unique_ptr<Algorithm> algorithm_;
  std::vector<std::vector<Trajectory>> pending_;  // per agent
  std::vector<std::int64_t> versions_;            // per agent: weights published so far
  // World episodes are UAV-episodes / N, counted in UAV-episodes so that agents updating in
  // different calls (async) never lose a fraction.
  std::int64_t uav_episodes_ = 0, episodes_ = 0, env_steps_ = 0, updates_ = 0;
  std::int64_t fallback_slots_ = 0;
  std::map<std::string, std::int64_t> drops_;
  std::vector<double> last_episode_means_;
  double last_lag_mean_ = 0;
  std::int64_t last_lag_max_ = 0;
  double last_update_s_ = 0;
  Rng rng_;
};

// `config` with run.algorithm set from its name ("ppo", ...); throws std::invalid_argument on an
// unknown name.
config::RunConfig WithAlgorithm(config::RunConfig config, const std::string& name);

}  // namespace uavmec::rl
