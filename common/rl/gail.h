// GAIL (Ho and Ermon 2016) as a reward shaper: a discriminator D(o, flight, alloc) trained to tell
// the Expert's pairs from the agent's, and the intrinsic reward it gives the agent
// (docs/model.md section 8, steps 1-2).
//
// Reading map: Train (one epoch of minibatches of [expert | agent] pairs, BCE with the expert
// labelled 1, an optional gradient penalty on interpolates, an optional skip while the
// discriminator is too accurate), then AddIntrinsicReward (r_M = r_E + alpha r_I with
// r_I = log D clipped below, or -log(1 - D) clipped above).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "base/rng.h"
#include "config.pb.h"
#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "nn/optimizer.h"
#include "rl/algorithm.h"
#include "rl/checkpoint_state.h"
#include "rl/expert_buffer.h"

namespace uavmec::rl {

// r_I of one agent pair from the discriminator's logit l (D = sigmoid(l), the probability of
// "expert"): log D clipped below at `clip` (REWARD_LOG_D), -log(1 - D) clipped above at -clip,
// or log D - log(1 - D) = l clipped to [clip, -clip] (REWARD_LOGIT).
double IntrinsicReward(double logit, config::IntrinsicRewardForm form, double clip);

// The connected count of one raw observation: the leading run of set connected flags among the
// observed SDs (docs/model.md section 5: SD k's flag is row 3 + 7k + 5), at most `max_served`.
int ConnectedCount(const float* raw_obs, int observed_sds, int max_served);

// gail.mask_unused_alloc: zeroes, per column, the allocation components (S slots, then idle) at
// and beyond that column's connected count, idle included.
void MaskUnusedAlloc(const Eigen::MatrixXf& raw_obs, int observed_sds,
                     Eigen::Ref<Eigen::MatrixXf> alloc);

// gail.intrinsic_fraction: r <- (r - mean r) / std r * scale (population std; a constant r,
// which carries no preference, becomes 0).
void StandardizeToScale(double scale, std::vector<double>* r);

struct DiscriminatorFigures {
  double loss = 0, accuracy = 0, expert_d = 0, agent_d = 0;
  int steps_skipped = 0;  // 1 when the accuracy skip left this update without a step
  // What ran, for the FLOP count (rl/flop_model.h): epochs of steps (gail.epochs, or 0 when
  // skipped) and whether the skip check's forward of every pair ran (gail.skip_accuracy < 1).
  double epochs = 0;
  bool skip_checked = false;
};

class GailDiscriminator {
 public:
  // Initialised from `rng` (the agent's stream, after its own networks).
  GailDiscriminator(const config::RunConfig& config, int obs_dim, int alloc_dim, Rng& rng);

  // One training pass on the agent's batch (normalised observations, raw flight samples, alloc
  // samples; one column per agent step) against as many expert pairs drawn from `expert`, whose
  // observations go through the policy's normaliser `norm`. Draws from `rng`.
  // `raw_obs` (the same steps before normalisation) only feeds gail.mask_unused_alloc.
  DiscriminatorFigures Train(const Eigen::MatrixXf& raw_obs, const Eigen::MatrixXf& obs_n,
                             const Eigen::MatrixXf& flight, const Eigen::MatrixXf& alloc,
                             const ExpertBuffer& expert, const nn::RunningMeanStd& norm, Rng& rng);
  // reward += alpha r_I on the pairs of the last Train (r_I normalised against the reward's own
  // r_E when gail.intrinsic_fraction > 0); returns the mean r_I before normalisation.
  double AddIntrinsicReward(double alpha, Eigen::RowVectorXf* reward);

  NetworkState Network() { return {"discriminator", &mlp_, &adam_}; }
  // The [expert | agent] pairs of the last step Train took, columns as they were fed to D: what
  // shows which agent pairs shared a minibatch.
  const Eigen::MatrixXf& last_minibatch() const { return mb_pairs_; }
  // The gradient penalty's interpolates of that step, one per expert / agent pair.
  const Eigen::MatrixXf& last_interpolates() const { return mb_interpolates_; }
  void SetLearningRate(double lr) { adam_.set_lr(lr); }

 private:
  config::RunConfig config_;
  int obs_dim_, alloc_dim_, observed_sds_;
  nn::Mlp<float> mlp_;
  nn::Adam<float> adam_;
  Eigen::MatrixXf agent_in_, expert_in_, expert_obs_, expert_flight_, expert_alloc_, expert_obs_n_,
      mb_pairs_, mb_interpolates_;
  Eigen::RowVectorXf mb_logits_, mb_dexpert_, mb_dagent_, mb_dlogits_;
  std::vector<int> perm_;
  std::vector<double> r_i_;
};

}  // namespace uavmec::rl
