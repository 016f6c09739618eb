// MAPPO (Yu et al. 2022; docs/model.md section 9): each UAV's actors learn exactly as PPO's, but
// the values come from one centralised critic on the joint observation of the world, the N UAVs'
// observations at the same slot of the same episode concatenated in uav order, through its own
// running normaliser.
//
// Each UAV learns from its own reward, so the critic has one value head per UAV (head n is V_n
// of the joint state); a single shared scalar could not fit N different returns.
//
// Reading map of one round (all agents update together, on whole worlds):
//   1 every agent: BeginUpdate, ScaleRewards (as PPO)
//   2 join: the round's trajectories by (group, first episode) into worlds; the joint
//     observation matrix, column (world x replicas + replica) x slots + slot
//   3 values: the critic's heads at each agent's columns; every agent: GAE
//   4 in parallel: every agent's policy epochs, and the critic's epochs on the joint states with
//     each head's target the scaled return of its UAV
//   5 every agent: EndUpdate; the joint normaliser takes the batch
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "nn/optimizer.h"
#include "rl/ppo.h"

namespace uavmec::rl {

class Mappo : public Algorithm {
 public:
  // PPO's actors; only the critic is centralised.
  static constexpr ActorKind kActorKind = ActorKind::kStochastic;

  Mappo(const config::RunConfig& config, const AgentLayout& layout);

  ActorKind actor_kind() const override { return kActorKind; }
  std::int64_t max_policy_lag() const override { return config_.ppo().max_policy_lag(); }
  bool joins_worlds() const override { return true; }
  std::vector<UpdateStats> Update(const Round& round, const ParallelFor& parallel) override;
  ActorWeights Weights(int agent, int uav, std::int64_t version) const override;
  std::vector<std::string> MetricNames() const override { return PpoMetricNames(); }
  void Save(checkpoint::Checkpoint* ckpt) const override;
  void Restore(const checkpoint::Checkpoint& ckpt) override;

  // The last round's central-critic inputs, raw: column (w R + r) T + s stacks every UAV's
  // observation at slot s of replica r of joined world w (R replicas, T slots).
  const Eigen::MatrixXf& joint_observations() const { return joint_obs_; }
  // ...and as the central critic saw them, through the joint normaliser.
  const Eigen::MatrixXf& joint_observations_normalized() const { return joint_obs_n_; }
  // Agent a, whose values() after an update are those its advantages used.
  PpoAgent& agent(int a) { return *agents_.at(a); }

 private:
  // Where an agent's batch column comes from in the joint batch.
  struct Source {
    int joint_column;
    int head;  // the UAV
  };
  void JoinWorlds(const Round& round);
  void TrainCritic(double* value_loss, double* grad_norm);

  config::RunConfig config_;
  AgentLayout layout_;
  std::vector<std::unique_ptr<PpoAgent>> agents_;
  nn::Mlp<float> critic_;
  nn::Adam<float> critic_adam_;
  nn::RunningMeanStd joint_norm_;
  Rng critic_rng_;
  bool joint_norm_seeded_now_ = false;

  // The round, joined: joint observations (raw and normalised), the targets of every head, and
  // for each batch of the round, the source of each of its agent's columns.
  int joint_columns_ = 0;
  Eigen::MatrixXf joint_obs_, joint_obs_n_, targets_, values_;
  std::vector<std::vector<Source>> sources_;
  Eigen::MatrixXf mb_obs_, mb_targets_;
  Eigen::RowVectorXf mb_value_flat_, mb_target_flat_, mb_dvalue_flat_;
  Eigen::MatrixXf mb_dvalue_;
  std::vector<int> perm_;
};

}  // namespace uavmec::rl
