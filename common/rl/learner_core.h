// The learning core of the learner process: takes trajectory batches and expert samples (plain
// structs that mirror the DDS types), runs the DPPOIL or PPO update of each agent once its batch
// is complete, and hands out versioned actor weights. It knows nothing of DDS: the learner
// process feeds it from topics, the in-process driver and the tests feed it directly.
//
// Agents: one per UAV (the paper's default), or one shared by all UAVs with
// network.share_parameters. An agent updates on run.groups x run.replicas episodes of each UAV it
// serves, assembled in a fixed order (sync: the batch whose index is the agent's version, then
// group and uav; async: oldest policy version first) so the result does not depend on arrival
// order; agents update in parallel on a small thread pool (per-UAV networks are independent).
// In sync mode (run.sync) no agent updates before every agent's batch is complete, so all UAVs'
// versions advance together and a worker that was restarted catches up at the next barrier.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "checkpoint.pb.h"
#include "config.pb.h"
#include "rl/agent.h"
#include "rl/expert_buffer.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

enum class Algo { kPpo, kDppoil };
Algo ParseAlgo(const std::string& name);  // "ppo" | "dppoil"; throws std::invalid_argument
const char* AlgoName(Algo algo);

class LearnerCore {
 public:
  LearnerCore(const config::RunConfig& config, Algo algo, int num_threads = 2);
  ~LearnerCore();

  const config::RunConfig& config() const { return config_; }
  Algo algo() const { return algo_; }
  int num_uavs() const { return num_uavs_; }
  int obs_dim() const { return obs_dim_; }
  int alloc_dim() const { return alloc_dim_; }

  // Accepts a trajectory into its agent's pending batch, or drops it and returns the cause
  // ("dims", "uav", "group", "stale", "future", "duplicate"), counted in drops(). Dimensions are
  // checked here too, so a caller that forgot to validate cannot corrupt a batch.
  std::string AddTrajectory(Trajectory trajectory);
  // Adds expert pairs to the agent of s.uav; returns a drop cause or "".
  std::string AddExpertSamples(const ExpertSamples& s);
  bool ExpertBufferFull() const;  // every agent's buffer
  bool NeedsExpert() const { return algo_ == Algo::kDppoil; }

  // Runs the update of every agent whose batch is complete. Returns the stats of those updated
  // (empty when none was ready).
  std::vector<UpdateStats> UpdateReady();

  // Current weights for `uav` (with sharing, the shared agent's, under that uav).
  ActorWeights Weights(int uav) const;
  std::int64_t version(int uav) const;
  std::int64_t min_version() const;

  // The intrinsic-reward scale at the current point of training (MODEL.md section 8 schedule).
  double CurrentAlpha() const;

  std::int64_t episodes() const { return episodes_; }
  std::int64_t env_steps() const { return env_steps_; }
  std::int64_t updates() const { return updates_; }
  const std::map<std::string, std::int64_t>& drops() const { return drops_; }
  void CountDrop(const std::string& cause) { ++drops_[cause]; }
  // Per-episode figures of the trajectories consumed by the last UpdateReady, summed over UAVs
  // per episode and averaged over episodes: kNumEpisodeFields values.
  const std::vector<double>& last_episode_means() const { return last_episode_means_; }

  checkpoint::Checkpoint ToCheckpoint() const;
  // Restores everything a checkpoint holds; throws std::invalid_argument naming what does not
  // match this core's config and algorithm.
  void Restore(const checkpoint::Checkpoint& ckpt);

 private:
  int AgentOf(int uav) const { return share_ ? 0 : uav; }

  config::RunConfig config_;
  Algo algo_;
  int num_uavs_, obs_dim_, alloc_dim_, steps_, replicas_, groups_;
  bool share_;
  int num_threads_;
  std::vector<std::unique_ptr<Agent>> agents_;
  std::vector<std::unique_ptr<ExpertBuffer>> expert_;
  std::vector<std::vector<Trajectory>> pending_;  // per agent
  // World episodes are UAV-episodes / N, counted in UAV-episodes so that agents updating in
  // different calls (async) never lose a fraction.
  std::int64_t uav_episodes_ = 0, episodes_ = 0, env_steps_ = 0, updates_ = 0;
  std::map<std::string, std::int64_t> drops_;
  std::vector<double> last_episode_means_;
  Rng rng_;
};

}  // namespace uavmec::rl
