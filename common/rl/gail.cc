#include "rl/gail.h"

#include <algorithm>
#include <numeric>

#include "rl/actor.h"
#include "rl/losses.h"
#include "rl/ppo_util.h"

namespace uavmec::rl {

double IntrinsicReward(double logit, config::IntrinsicRewardForm form, double clip) {
  // log D = log sigmoid(l); -log(1 - D) = -log sigmoid(-l).
  return form == config::REWARD_LOG_D ? std::max(LogSigmoid(logit), clip)
                                      : std::min(-LogSigmoid(-logit), -clip);
}

GailDiscriminator::GailDiscriminator(const config::RunConfig& config, int obs_dim, int alloc_dim,
                                     Rng& rng)
    : config_(config),
      obs_dim_(obs_dim),
      alloc_dim_(alloc_dim),
      mlp_(LayerSizes(obs_dim + kFlightDim + alloc_dim, config.network().hidden(),
                      config.network().layers(), 1)),
      adam_(mlp_.num_params(), AdamFrom(config.network())) {
  mlp_.InitOrthogonal(rng, 1.0);
}

DiscriminatorFigures GailDiscriminator::Train(const Eigen::MatrixXf& obs_n,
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
  const int n = static_cast<int>(reward->size());
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double r_i = IntrinsicReward(logits(0, i), config_.gail().reward_form(), clip);
    sum += r_i;
    (*reward)[i] += static_cast<float>(alpha * r_i);
  }
  return sum / n;
}

}  // namespace uavmec::rl
