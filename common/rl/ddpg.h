// DDPG (Lillicrap et al. 2016, as Stable-Baselines3 sets it; docs/model.md section 9): per agent
// a deterministic actor (tanh flight, softmax allocation), a Q critic on [o, flight, alloc],
// target networks with Polyak averaging and a replay buffer; workers explore with Gaussian noise
// (Exploration in actor.h).
//
// Reading map of one round (every agent in parallel, on its own data only):
//   1 the batch's observations go into the agent's observation normaliser, its transitions
//     into the agent's replay buffer
//   2 once the buffer holds warm-up transitions (and a minibatch): gradient_steps_ratio x the
//     batch's transitions gradient steps (off_policy.h's reading map), each on a minibatch
//     drawn from the agent's stream, observations normalised with the current statistics
//
// Staleness: off-policy data is never dropped for policy lag; the replay buffer's capacity is
// what bounds its age. Sync mode still consumes batches by index (the core's rules).
#pragma once

#include <memory>
#include <vector>

#include "rl/algorithm.h"
#include "rl/off_policy.h"
#include "rl/replay.h"

namespace uavmec::rl {

// The metrics columns of DDPG and MADDPG.
std::vector<std::string> OffPolicyMetricNames();

// How many gradient steps a batch of `transitions` transitions brings (at least one).
int GradientSteps(const config::Ddpg& ddpg, std::int64_t transitions);

class Ddpg : public Algorithm {
 public:
  static constexpr ActorKind kActorKind = ActorKind::kDeterministic;

  Ddpg(const config::RunConfig& config, const AgentLayout& layout);

  ActorKind actor_kind() const override { return kActorKind; }
  std::int64_t max_policy_lag() const override;
  std::vector<UpdateStats> Update(const Round& round, const ParallelFor& parallel) override;
  ActorWeights Weights(int agent, int uav, std::int64_t version) const override;
  std::vector<std::string> MetricNames() const override { return OffPolicyMetricNames(); }
  void Save(checkpoint::Checkpoint* ckpt) const override;
  void Restore(const checkpoint::Checkpoint& ckpt) override;

  // Agent `agent`'s last gradient step: the replay entries it drew and the raw o' of each (for
  // tests; a terminal entry's own o stands in for its masked-out o').
  const std::vector<std::int64_t>& last_indices(int agent) const { return scratch_.at(agent).idx; }
  const Eigen::MatrixXf& last_next_observations(int agent) const {
    return scratch_.at(agent).next_obs;
  }

 private:
  UpdateStats Train(int agent, const std::vector<const Trajectory*>& batch);

  config::RunConfig config_;
  AgentLayout layout_;
  std::vector<std::unique_ptr<DeterministicLearner>> learners_;
  std::vector<std::unique_ptr<ReplayBuffer>> replay_;
  // Minibatch scratch per agent.
  struct Scratch {
    std::vector<std::int64_t> idx;
    Eigen::MatrixXf obs, next_obs, obs_n, next_obs_n, next_action, x, next_x;
    Eigen::RowVectorXf y;
  };
  std::vector<Scratch> scratch_;
};

}  // namespace uavmec::rl
