// The seam between the learner core and a learning algorithm.
//
// The core (learner_core.h) does what every algorithm needs the same way: it admits and checks
// trajectories, drops duplicates and data from the future or past the algorithm's policy lag,
// holds the sync barrier, orders each agent's batch so that arrival order never matters, keeps
// the weights versions and counters, and fans updates out over its threads. An Algorithm owns the
// rest: its networks and optimisers, its schedules, how old data may be, its checkpoint section
// and its metrics columns. It sees the whole round, every agent's batch at once, so a centralised
// critic can join the agents' trajectories of one world.
//
// Implementations: Ppo (ppo.h), Dppoil (dppoil.h: PPO with the GAIL reward shaper of gail.h),
// Mappo (mappo.h), Ddpg (ddpg.h) and Maddpg (maddpg.h) over off_policy.h and replay.h.
// MakeAlgorithm picks one by the config's run.algorithm; docs/architecture.md says how to add one.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "checkpoint.pb.h"
#include "config.pb.h"
#include "rl/actor.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

// What one agent's update measured: named values, in the order of the algorithm's MetricNames().
class UpdateStats {
 public:
  void Set(const std::string& name, double value);
  // Throws std::out_of_range naming `name` when this update did not measure it.
  double Get(const std::string& name) const;
  bool Has(const std::string& name) const;
  const std::vector<std::pair<std::string, double>>& values() const { return values_; }

  int samples = 0;  // agent steps learned from

 private:
  std::vector<std::pair<std::string, double>> values_;
};

// Who learns what: the run's dimensions and how UAVs map to agents (one per UAV, or one shared by
// all with network.share_parameters).
struct AgentLayout {
  int num_uavs = 0, obs_dim = 0, alloc_dim = 0, slots = 0, replicas = 0, groups = 0;
  bool share = false;

  static AgentLayout FromConfig(const config::RunConfig& config);
  int num_agents() const { return share ? 1 : num_uavs; }
  int AgentOf(int uav) const { return share ? 0 : uav; }
  // Episodes one agent updates on: every group's batch of each UAV it serves.
  int episodes_per_update() const { return groups * replicas * (share ? num_uavs : 1); }
};

// Where training stands when a round starts, for schedules (learning rate, intrinsic reward).
struct TrainingProgress {
  std::int64_t episodes = 0;        // world episodes learned from before this round
  std::int64_t total_episodes = 0;  // run.episodes
};

// network.anneal_learning_rate's schedule for a learning rate `base`: base x (1 - episodes /
// total) at this round, floored at 0 (docs/model.md). Every learner that anneals uses it.
inline double AnnealedLearningRate(double base, const TrainingProgress& p) {
  const double left = 1.0 - static_cast<double>(p.episodes) / static_cast<double>(p.total_episodes);
  return base * (left > 0.0 ? left : 0.0);
}

// The trajectories of one update round: for each agent that updates, its batch in the core's
// fixed order. Every pointer stays valid until Update returns.
struct Round {
  struct Batch {
    int agent = 0;
    std::vector<const Trajectory*> trajectories;
  };
  std::vector<Batch> batches;  // ascending agent
  TrainingProgress progress;
};

// Expert pairs held over all agents, and the buffers' total capacity (0 / 0 without an expert).
struct ExpertFill {
  std::int64_t samples = 0, capacity = 0;
};

// Runs task(0) ... task(count - 1), possibly in parallel, and returns when all are done. Tasks
// must not depend on each other or on which thread runs them.
using ParallelFor = std::function<void(int count, const std::function<void(int)>& task)>;

class Algorithm {
 public:
  virtual ~Algorithm() = default;

  // The actor it trains, which its workers must build to play its weights. Each implementation
  // declares it as a constant kActorKind too, so that ActorKindOf knows it without building one.
  virtual ActorKind actor_kind() const = 0;
  // How many versions older than its agent a trajectory may be and still be learned from.
  virtual std::int64_t max_policy_lag() const = 0;
  // True when an update needs the trajectories of every UAV of the same worlds (a centralised
  // critic): the core then updates all agents together, on whole worlds only, in async mode too.
  virtual bool joins_worlds() const { return false; }

  // Expert demonstrations (DPPOIL): whether the algorithm uses them, whether it has enough to
  // start learning, and taking a set (dimensions already checked by the core).
  virtual bool needs_expert() const { return false; }
  virtual bool expert_ready() const { return true; }
  // Returns how many of the samples did not fit (the buffer keeps the first it was given).
  virtual int AddExpertSamples(int /*agent*/, const ExpertSamples& samples) {
    return samples.count;
  }
  virtual ExpertFill expert_fill() const { return {}; }

  // One update of every agent in round.batches; returns one UpdateStats per batch, in order.
  virtual std::vector<UpdateStats> Update(const Round& round, const ParallelFor& parallel) = 0;

  // The actor weights agent `agent` publishes for `uav`.
  virtual ActorWeights Weights(int agent, int uav, std::int64_t version) const = 0;

  // The metrics columns of this algorithm's UpdateStats, in order.
  virtual std::vector<std::string> MetricNames() const = 0;

  // Writes the algorithm's section into `ckpt`, whose agents() already hold one entry per agent
  // (uav and version filled by the core). Restore reads it back or throws std::invalid_argument
  // naming what does not fit, having changed nothing the caller will use.
  virtual void Save(checkpoint::Checkpoint* ckpt) const = 0;
  virtual void Restore(const checkpoint::Checkpoint& ckpt) = 0;
};

// "dppoil", "ppo", "mappo", "ddpg", "maddpg": run.algorithm in lower case, as --algo spells it.
std::string AlgorithmName(config::Run::Algorithm algorithm);
// The inverse; throws std::invalid_argument listing the known names.
config::Run::Algorithm ParseAlgorithm(const std::string& name);
// Every known name, for help texts.
std::vector<std::string> AlgorithmNames();

// The actor the run's algorithm trains and its workers play: its class's kActorKind. Throws
// std::invalid_argument, as MakeAlgorithm does, for a value no class implements.
ActorKind ActorKindOf(config::Run::Algorithm algorithm);

// How a deterministic actor explores on a batch played with weights `version`: uniform random
// actions while the UAV's transitions so far (version x groups x replicas x slots) are under
// exploration.warmup_transitions, then the configured noise on its decay schedule. Workers and
// the in-process driver both call it, so a sync run stays bit-reproducible.
Exploration ExplorationAt(const config::RunConfig& config, std::int64_t version);

std::unique_ptr<Algorithm> MakeAlgorithm(const config::RunConfig& config,
                                         const AgentLayout& layout);

}  // namespace uavmec::rl
