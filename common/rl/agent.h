// The learner's state for one UAV (or for all, with parameter sharing) and its DPPOIL update
// (MODEL.md section 8): discriminator step, intrinsic reward, GAE on the mixed reward, then PPO
// with one clipped surrogate per policy, a value loss and entropy bonuses. PPO is the same update
// without the discriminator (alpha = 0).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "base/rng.h"
#include "config.pb.h"
#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "nn/optimizer.h"
#include "rl/actor.h"
#include "rl/expert_buffer.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

// What one update measured: the diagnostics practitioners look for (CleanRL's set, per policy).
struct UpdateStats {
  double policy_loss_flight = 0, policy_loss_alloc = 0, value_loss = 0;
  double entropy_flight = 0, entropy_alloc = 0;
  double approx_kl_flight = 0, approx_kl_alloc = 0;
  double clip_fraction_flight = 0, clip_fraction_alloc = 0;
  double explained_variance = 0;
  double flight_epochs = 0, alloc_epochs = 0;  // epochs run before target-KL early stopping
  double grad_norm_flight = 0, grad_norm_alloc = 0, grad_norm_critic = 0;
  double disc_loss = 0, disc_accuracy = 0, disc_expert_d = 0, disc_agent_d = 0;
  int disc_steps_skipped = 0;
  double intrinsic_reward = 0, alpha = 0;
  double extrinsic_reward = 0;  // mean per step
  int samples = 0;
};

class Agent {
 public:
  // With use_discriminator false the agent is plain PPO.
  Agent(const config::RunConfig& config, int obs_dim, int alloc_dim, int episodes_per_update,
        bool use_discriminator, std::uint64_t seed);

  Actor& actor() { return actor_; }
  const Actor& actor() const { return actor_; }
  bool has_discriminator() const { return disc_ != nullptr; }
  std::int64_t version() const { return version_; }

  // One update on complete episodes (all with the same step count), alpha the current intrinsic
  // reward scale. expert may be null for PPO. Increments version().
  UpdateStats Update(const std::vector<const Trajectory*>& batch, const ExpertBuffer* expert,
                     double alpha);

  // Checkpoint access.
  struct NetworkRef {
    const char* name;
    nn::Mlp<float>* mlp;
    nn::Adam<float>* adam;
  };
  std::vector<NetworkRef> Networks();
  nn::Adam<float>& log_std_adam() { return log_std_adam_; }
  nn::ReturnScaler& return_scaler() { return return_scaler_; }
  Rng& rng() { return rng_; }
  void set_version(std::int64_t v) { version_ = v; }
  // Sets the learning rate of every optimiser (a schedule; the moments are kept).
  void SetLearningRate(double lr);

 private:
  void Assemble(const std::vector<const Trajectory*>& batch);
  void TrainDiscriminator(const ExpertBuffer& expert, UpdateStats* stats);
  void ComputeAdvantages(double alpha, UpdateStats* stats);
  void PpoEpochs(UpdateStats* stats);
  void Gather(const std::vector<int>& idx, int begin, int count);

  config::RunConfig config_;
  int obs_dim_, alloc_dim_, episodes_per_update_;
  Actor actor_;
  nn::Mlp<float> critic_;
  std::unique_ptr<nn::Mlp<float>> disc_;
  nn::Adam<float> flight_adam_, log_std_adam_, alloc_adam_, critic_adam_;
  std::unique_ptr<nn::Adam<float>> disc_adam_;
  nn::ReturnScaler return_scaler_;
  Rng rng_;
  std::int64_t version_ = 0;

  // The batch, episode-major: column e * steps + t is slot t of episode e.
  int steps_ = 0, episodes_ = 0, n_ = 0;
  Eigen::MatrixXf obs_, obs_n_, a1_, a2_, disc_in_;
  Eigen::RowVectorXf logp1_old_, logp2_old_, reward_, values_, adv_, returns_;
  std::vector<std::uint8_t> done_;
  // Minibatch buffers.
  Eigen::MatrixXf mb_obs_, mb_a1_, mb_a2_, mb_dmean_, mb_dz_, mb_expert_, mb_agent_, mb_mix_;
  Eigen::RowVectorXf mb_logp1_old_, mb_logp2_old_, mb_adv_, mb_ret_, mb_logp_, mb_w_, mb_went_,
      mb_ent_, mb_dv_, mb_de_, mb_da_;
  Eigen::VectorXf dlog_std_;
  Eigen::MatrixXf expert_obs_n_;
  std::vector<int> perm_;
};

}  // namespace uavmec::rl
