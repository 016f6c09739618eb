#include "rl/gail.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "rl/actor.h"
#include "rl/losses.h"
#include "rl/ppo_util.h"

namespace uavmec::rl {

double IntrinsicReward(double logit, config::IntrinsicRewardForm form, double clip) {
  // log D = log sigmoid(l); -log(1 - D) = -log sigmoid(-l); log D - log(1 - D) = l.
  switch (form) {
    case config::REWARD_LOG_D:
      return std::max(LogSigmoid(logit), clip);
    case config::REWARD_LOGIT:
      return std::clamp(logit, clip, -clip);
    default:
      return std::min(-LogSigmoid(-logit), -clip);
  }
}

int ConnectedCount(const float* raw_obs, int observed_sds, int max_served) {
  const int shown = std::min(observed_sds, max_served);
  int k = 0;
  while (k < shown && raw_obs[3 + 7 * k + 5] > 0.5f) ++k;
  return k;
}

void MaskUnusedAlloc(const Eigen::MatrixXf& raw_obs, int observed_sds,
                     Eigen::Ref<Eigen::MatrixXf> alloc) {
  const int slots = static_cast<int>(alloc.rows()) - 1;
  for (int i = 0; i < alloc.cols(); ++i) {
    const int c = ConnectedCount(raw_obs.col(i).data(), observed_sds, slots);
    alloc.col(i).tail(slots + 1 - c).setZero();
  }
}

void StandardizeToScale(double scale, std::vector<double>* r) {
  const double n = static_cast<double>(r->size());
  if (r->empty()) return;
  double mean = 0, var = 0;
  for (double x : *r) mean += x / n;
  for (double x : *r) var += (x - mean) * (x - mean) / n;
  const double sd = std::sqrt(var);
  for (double& x : *r) x = sd > 1e-12 ? (x - mean) / sd * scale : 0.0;
}

GailDiscriminator::GailDiscriminator(const config::RunConfig& config, int obs_dim, int alloc_dim,
                                     Rng& rng)
    : config_(config),
      obs_dim_(obs_dim),
      alloc_dim_(alloc_dim),
      observed_sds_(config.scenario().observed_sds()),
      mlp_(LayerSizes(obs_dim + kFlightDim + alloc_dim, config.network().hidden(),
                      config.network().layers(), 1)),
      adam_(mlp_.num_params(), AdamFrom(config.network())) {
  mlp_.InitOrthogonal(rng, 1.0);
  // Connected SDs beyond the observed ones would have no flag to count.
  if (config.gail().mask_unused_alloc() &&
      config.scenario().observed_sds() < config.scenario().max_served()) {
    throw std::invalid_argument(
        "gail.mask_unused_alloc needs scenario.observed_sds >= scenario.max_served");
  }
}

DiscriminatorFigures GailDiscriminator::Train(const Eigen::MatrixXf& raw_obs,
                                              const Eigen::MatrixXf& obs_n,
                                              const Eigen::MatrixXf& flight,
                                              const Eigen::MatrixXf& alloc,
                                              const ExpertBuffer& expert,
                                              const nn::RunningMeanStd& norm, Rng& rng) {
  const int in_dim = obs_dim_ + kFlightDim + alloc_dim_;
  const int n = static_cast<int>(obs_n.cols());
  // Agent pairs (o, clip(flight), alloc), observations through the policy's normaliser.
  agent_in_.resize(in_dim, n);
  agent_in_.topRows(obs_dim_) = obs_n;
  agent_in_.middleRows(obs_dim_, kFlightDim) = flight.cwiseMax(-1.0f).cwiseMin(1.0f);
  agent_in_.bottomRows(alloc_dim_) = alloc;
  // As many expert pairs.
  expert.Sample(rng, n, &expert_obs_, &expert_flight_, &expert_alloc_);
  norm.Normalize(expert_obs_, &expert_obs_n_);
  expert_in_.resize(in_dim, n);
  expert_in_.topRows(obs_dim_) = expert_obs_n_;
  expert_in_.middleRows(obs_dim_, kFlightDim) = expert_flight_;
  expert_in_.bottomRows(alloc_dim_) = expert_alloc_;
  if (config_.gail().mask_unused_alloc()) {
    MaskUnusedAlloc(raw_obs, observed_sds_, agent_in_.bottomRows(alloc_dim_));
    MaskUnusedAlloc(expert_obs_, observed_sds_, expert_in_.bottomRows(alloc_dim_));
  }

  const config::Gail& g = config_.gail();
  // Skipping the step while D is already this accurate keeps r_I off its clip.
  const bool skip = [&] {
    if (g.skip_accuracy() >= 1.0) return false;
    Eigen::RowVectorXf le = mlp_.Forward(expert_in_).row(0);
    Eigen::RowVectorXf la = mlp_.Forward(agent_in_).row(0);
    return DiscriminatorLoss<float>(le, la, &mb_dexpert_, &mb_dagent_).accuracy > g.skip_accuracy();
  }();
  const int parts = config_.ppo().minibatches();
  DiscriminatorFigures out;
  int steps = 0;
  perm_.resize(n);
  std::iota(perm_.begin(), perm_.end(), 0);
  for (int epoch = 0; epoch < g.epochs() && !skip; ++epoch) {
    Shuffle(perm_, rng);
    for (int k = 0; k < parts; ++k) {
      const auto [begin, end] = Chunk(n, parts, k);
      const int m = end - begin;
      // [expert | agent] as one 2m-column batch: one forward and one backward.
      mb_pairs_.resize(in_dim, 2 * m);
      for (int i = 0; i < m; ++i) {
        mb_pairs_.col(i) = expert_in_.col(begin + i);
        mb_pairs_.col(m + i) = agent_in_.col(perm_[begin + i]);
      }
      mlp_.ZeroGrad();
      const auto logits = mlp_.Forward(mb_pairs_);
      mb_logits_ = logits.row(0);
      const DiscriminatorStats ds = DiscriminatorLoss<float>(mb_logits_.head(m), mb_logits_.tail(m),
                                                             &mb_dexpert_, &mb_dagent_);
      mb_dlogits_.resize(2 * m);
      mb_dlogits_ << mb_dexpert_, mb_dagent_;
      mlp_.Backward(mb_pairs_, mb_dlogits_);
      if (g.gradient_penalty() > 0) {
        // On random interpolates of the expert and agent pairs (Gulrajani et al. 2017).
        mb_interpolates_.resize(in_dim, m);
        for (int i = 0; i < m; ++i) {
          const float u = static_cast<float>(rng.Uniform());
          mb_interpolates_.col(i) = u * mb_pairs_.col(i) + (1.0f - u) * mb_pairs_.col(m + i);
        }
        mlp_.AccumulateGradientPenalty(mb_interpolates_, static_cast<float>(g.gradient_penalty()));
      }
      nn::ClipGradNorm<float>({mlp_.grads()}, config_.network().max_grad_norm());
      adam_.Step(mlp_.params(), mlp_.grads());
      out.loss += ds.loss;
      out.accuracy += ds.accuracy;
      out.expert_d += ds.expert_d;
      out.agent_d += ds.agent_d;
      ++steps;
    }
  }
  out.epochs = static_cast<double>(steps) / parts;
  out.skip_checked = g.skip_accuracy() < 1.0;
  if (steps > 0) {
    AverageOver({&out.loss, &out.accuracy, &out.expert_d, &out.agent_d}, steps);
  } else {
    out.steps_skipped = 1;
  }
  return out;
}

double GailDiscriminator::AddIntrinsicReward(double alpha, Eigen::RowVectorXf* reward) {
  const auto logits = mlp_.Forward(agent_in_);
  const double clip = config_.gail().reward_clip();
  const double fraction = config_.gail().intrinsic_fraction();
  const int n = static_cast<int>(reward->size());
  double sum = 0;
  if (fraction <= 0) {
    for (int i = 0; i < n; ++i) {
      const double r_i = IntrinsicReward(logits(0, i), config_.gail().reward_form(), clip);
      sum += r_i;
      (*reward)[i] += static_cast<float>(alpha * r_i);
    }
    return sum / n;
  }
  // Scaled against this batch's extrinsic reward (all reward holds before shaping), so alpha is
  // a stated share of it rather than whatever log D's spread happens to be.
  double extrinsic = 0;
  r_i_.resize(n);
  for (int i = 0; i < n; ++i) {
    extrinsic += std::abs((*reward)[i]) / n;
    r_i_[i] = IntrinsicReward(logits(0, i), config_.gail().reward_form(), clip);
    sum += r_i_[i];
  }
  StandardizeToScale(fraction * extrinsic, &r_i_);
  for (int i = 0; i < n; ++i) (*reward)[i] += static_cast<float>(alpha * r_i_[i]);
  return sum / n;
}

}  // namespace uavmec::rl
