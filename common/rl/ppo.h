// PPO (Schulman et al. 2017) for the two policies of each UAV (docs/model.md sections 7 and 8).
//
// Reading map of one agent's update (PpoAgent, in the order Ppo::UpdateAgent calls it):
//   BeginUpdate        assemble the batch episode-major, seed / apply the observation normaliser
//   (ShapeRewards)     an algorithm's hook: DPPOIL adds alpha r_I here (dppoil.h)
//   ScaleRewards       return scaling (SB3 VecNormalize's reward normalisation)
//   EstimateValues     V(o) of the agent's own critic (MAPPO sets values() from its own instead)
//   ComputeAdvantages  GAE(gamma, lambda) on the (mixed) reward, returns = A + V
//   Epochs             epochs x minibatches of the clipped surrogate of each policy, with
//                      per-minibatch advantage normalisation, entropy bonuses, gradient clipping
//                      and per-policy target-KL early stopping; the own critic's MSE step on the
//                      same minibatch
//   EndUpdate          fold the batch into the observation normaliser
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "base/rng.h"
#include "config.pb.h"
#include "nn/distributions.h"
#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "nn/optimizer.h"
#include "rl/actor.h"
#include "rl/algorithm.h"
#include "rl/checkpoint_state.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

// What one PPO update measured: the diagnostics practitioners look for (CleanRL's set, per
// policy), plus the GAIL figures DPPOIL fills.
struct PpoStats {
  double policy_loss_flight = 0, policy_loss_alloc = 0, value_loss = 0;
  double entropy_flight = 0, entropy_alloc = 0;
  double approx_kl_flight = 0, approx_kl_alloc = 0;
  double clip_fraction_flight = 0, clip_fraction_alloc = 0;
  double explained_variance = 0;
  double flight_epochs = 0, alloc_epochs = 0;  // epochs run before target-KL early stopping
  double grad_norm_flight = 0, grad_norm_alloc = 0, grad_norm_critic = 0;
  double extrinsic_reward = 0;  // mean per agent step
  int samples = 0;
};

// The PPO metrics columns, in order, and a PpoStats as those columns.
std::vector<std::string> PpoMetricNames();
UpdateStats PpoUpdateStats(const PpoStats& s);

// One UAV's PPO learner (or all UAVs', with parameter sharing): its actor and their optimisers,
// its critic unless the values come from elsewhere (own_critic false: MAPPO), the return scaler,
// its RNG and the batch being learned from.
class PpoAgent {
 public:
  PpoAgent(const config::RunConfig& config, int obs_dim, int alloc_dim, int episodes_per_update,
           bool own_critic, std::uint64_t seed);

  Actor& actor() { return actor_; }
  const Actor& actor() const { return actor_; }
  Rng& rng() { return rng_; }
  bool has_critic() const { return critic_ != nullptr; }

  // The steps of one update, in order (see the reading map above).
  void BeginUpdate(const std::vector<const Trajectory*>& batch, PpoStats* stats);
  void ScaleRewards();
  void EstimateValues();
  void ComputeAdvantages(PpoStats* stats);
  void Epochs(PpoStats* stats);
  void EndUpdate();

  // The assembled batch, episode-major: column e * slots + t is slot t of episode e, episodes in
  // batch order (trajectory by trajectory, replica by replica).
  int columns() const { return n_; }
  int slots() const { return slots_; }
  const Eigen::MatrixXf& raw_obs() const { return obs_; }
  const Eigen::MatrixXf& obs_normalized() const { return obs_n_; }
  const Eigen::MatrixXf& flight() const { return flight_; }
  const Eigen::MatrixXf& alloc() const { return alloc_; }
  Eigen::RowVectorXf& reward() { return reward_; }
  Eigen::RowVectorXf& values() { return values_; }
  const Eigen::RowVectorXf& returns() const { return returns_; }

  // Sets the learning rate of every optimiser (a schedule; the moments are kept).
  void SetLearningRate(double lr);

  // Checkpoint: the networks in their checkpoint order (flight with its log-std, alloc, critic),
  // and the rest of the agent's state.
  std::vector<NetworkState> Networks();
  void Save(checkpoint::Agent* out);
  // `networks` are this agent's NetworkStates followed by any an algorithm adds.
  void Restore(const checkpoint::Agent& in, const std::vector<NetworkState>& networks,
               const std::string& who);

 private:
  void GatherMinibatch(const std::vector<int>& idx, int begin, int count);

  config::RunConfig config_;
  int obs_dim_, alloc_dim_, episodes_per_update_;
  Actor actor_;
  std::unique_ptr<nn::Mlp<float>> critic_;
  nn::Adam<float> flight_adam_, log_std_adam_, alloc_adam_;
  std::unique_ptr<nn::Adam<float>> critic_adam_;
  nn::ReturnScaler return_scaler_;
  Rng rng_;
  bool normalizer_seeded_now_ = false;

  // The batch, episode-major.
  int slots_ = 0, episodes_ = 0, n_ = 0;
  Eigen::MatrixXf obs_, obs_n_, flight_, alloc_;
  Eigen::RowVectorXf logp_flight_old_, logp_alloc_old_, reward_, values_, adv_, returns_;
  std::vector<std::uint8_t> done_;
  // Minibatch scratch, named for what it holds.
  Eigen::MatrixXf mb_obs_, mb_flight_, mb_alloc_, mb_dmean_, mb_dz_;
  Eigen::RowVectorXf mb_logp_flight_old_, mb_logp_alloc_old_, mb_adv_, mb_ret_, mb_logp_, mb_dlogp_,
      mb_dentropy_, mb_entropy_, mb_value_, mb_dvalue_;
  Eigen::VectorXf dlog_std_;
  nn::DirichletTerms mb_dirichlet_;
  std::vector<int> perm_;
};

// PPO: one PpoAgent per agent, updated independently (in parallel) on its own batch.
class Ppo : public Algorithm {
 public:
  static constexpr ActorKind kActorKind = ActorKind::kStochastic;

  Ppo(const config::RunConfig& config, const AgentLayout& layout);

  ActorKind actor_kind() const override { return kActorKind; }
  std::int64_t max_policy_lag() const override { return config_.ppo().max_policy_lag(); }
  std::vector<UpdateStats> Update(const Round& round, const ParallelFor& parallel) override;
  ActorWeights Weights(int agent, int uav, std::int64_t version) const override;
  std::vector<std::string> MetricNames() const override { return PpoMetricNames(); }
  void Save(checkpoint::Checkpoint* ckpt) const override;
  void Restore(const checkpoint::Checkpoint& ckpt) override;

  PpoAgent& agent(int a) { return *agents_.at(a); }

 protected:
  // Between BeginUpdate and ScaleRewards: a reward shaper adds to agent.reward() and writes its
  // own figures into *stats. PPO adds nothing.
  virtual void ShapeRewards(int /*agent*/, PpoAgent& /*agent*/, const TrainingProgress&,
                            UpdateStats* /*stats*/) {}
  // The networks an algorithm keeps per agent beside PpoAgent's (in checkpoint order).
  virtual std::vector<NetworkState> ExtraNetworks(int /*agent*/) const { return {}; }
  // Applies network.anneal_learning_rate to agent a.
  void ScheduleLearningRate(PpoAgent& agent, const TrainingProgress& progress) const;

  config::RunConfig config_;
  AgentLayout layout_;
  std::vector<std::unique_ptr<PpoAgent>> agents_;
};

}  // namespace uavmec::rl
