// MADDPG (Lowe et al. 2017; docs/model.md section 9): DDPG whose critic Q_n of agent n sees the
// observations and actions of all N UAVs of the world at that slot, joined at the learner as
// MAPPO's critic is; the target actions of every UAV come from its own target actor.
//
// Reading map of one round (all agents together, on whole worlds):
//   1 each agent's normaliser takes its UAV's observations; the round's worlds are joined and
//     every (world, replica, slot) becomes one joint transition of the shared replay buffer
//   2 once it holds the warm-up transitions: gradient steps, each on one minibatch of joint
//     transitions drawn for all agents (as Lowe et al.'s code does), in two parallel phases:
//     every UAV's target action a'_u = mu'_u(o'_u); then, per agent n, the critic step towards
//     y_n = scale r_n + gamma (1 - done) Q'_n(o', a'), the actor step on Q_n with a_n = mu_n(o_n)
//     and the others' actions as stored (plus Lowe et al.'s pre-activation penalty,
//     ddpg.maddpg_preactivation_l2), and agent n's Polyak averaging
// Parameter sharing is not supported (each UAV's critic is its own).
#pragma once

#include <memory>
#include <vector>

#include "rl/algorithm.h"
#include "rl/ddpg.h"
#include "rl/off_policy.h"
#include "rl/replay.h"

namespace uavmec::rl {

class Maddpg : public Algorithm {
 public:
  // DDPG's actors; only the critics are centralised.
  static constexpr ActorKind kActorKind = ActorKind::kDeterministic;

  Maddpg(const config::RunConfig& config, const AgentLayout& layout);

  ActorKind actor_kind() const override { return kActorKind; }
  std::int64_t max_policy_lag() const override;
  bool joins_worlds() const override { return true; }
  std::vector<UpdateStats> Update(const Round& round, const ParallelFor& parallel) override;
  ActorWeights Weights(int agent, int uav, std::int64_t version) const override;
  std::vector<std::string> MetricNames() const override { return OffPolicyMetricNames(); }
  void Save(checkpoint::Checkpoint* ckpt) const override;
  void Restore(const checkpoint::Checkpoint& ckpt) override;

  // The last gradient step: the joint replay entries it drew and UAV u's raw o' of each (for
  // tests; a terminal entry's own o stands in for its masked-out o').
  const std::vector<std::int64_t>& last_indices() const { return idx_; }
  const Eigen::MatrixXf& last_next_observations(int uav) const { return next_obs_.at(uav); }
  // The critics' input [o_1..o_N normalised, a_1..a_N] of the last gradient step.
  const Eigen::MatrixXf& last_joint_input() const { return x_; }

 private:
  config::RunConfig config_;
  AgentLayout layout_;
  std::vector<std::unique_ptr<DeterministicLearner>> learners_;
  ReplayBuffer replay_;  // joint transitions: N observations, N actions, N rewards
  Rng rng_;              // the minibatch draws, shared by the agents
  // Step scratch: per UAV normalised observations and target actions, the joint inputs.
  std::vector<std::int64_t> idx_;
  std::vector<Eigen::MatrixXf> obs_, next_obs_, obs_n_, next_obs_n_, next_action_, x_own_;
  Eigen::MatrixXf x_, next_x_;
  std::vector<Eigen::RowVectorXf> y_;
};

}  // namespace uavmec::rl
