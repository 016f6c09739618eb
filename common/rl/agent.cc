#include "rl/agent.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "nn/distributions.h"
#include "nn/init.h"
#include "rl/losses.h"

namespace uavmec::rl {
namespace {

nn::AdamOptions AdamFrom(const config::Network& n) {
  nn::AdamOptions o;
  o.lr = n.learning_rate();
  o.epsilon = n.adam_epsilon();
  return o;
}

template <typename T>
nn::Span<T> SpanOf(Eigen::Matrix<T, Eigen::Dynamic, 1>& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

// Splits n columns into `parts` contiguous chunks of nearly equal size: chunk k is [begin, end).
std::pair<int, int> Chunk(int n, int parts, int k) {
  return {static_cast<int>(static_cast<long>(n) * k / parts),
          static_cast<int>(static_cast<long>(n) * (k + 1) / parts)};
}

void Shuffle(std::vector<int>& v, Rng& rng) {
  for (int i = static_cast<int>(v.size()) - 1; i > 0; --i) {
    const int j = static_cast<int>(rng.Next() % static_cast<std::uint64_t>(i + 1));
    std::swap(v[i], v[j]);
  }
}

double Mean(const Eigen::RowVectorXf& v) { return v.size() ? v.cast<double>().mean() : 0.0; }

}  // namespace

Agent::Agent(const config::RunConfig& config, int obs_dim, int alloc_dim, int episodes_per_update,
             bool use_discriminator, std::uint64_t seed)
    : config_(config),
      obs_dim_(obs_dim),
      alloc_dim_(alloc_dim),
      episodes_per_update_(episodes_per_update),
      actor_(obs_dim, alloc_dim, config.network().hidden(), config.network().layers()),
      critic_(LayerSizes(obs_dim, config.network().hidden(), config.network().layers(), 1)),
      flight_adam_(actor_.flight().num_params(), AdamFrom(config.network())),
      log_std_adam_(kFlightDim, AdamFrom(config.network())),
      alloc_adam_(actor_.alloc().num_params(), AdamFrom(config.network())),
      critic_adam_(critic_.num_params(), AdamFrom(config.network())),
      return_scaler_(episodes_per_update, config.ppo().gamma()),
      rng_(seed) {
  actor_.Init(rng_, config.network().initial_log_std());
  critic_.InitOrthogonal(rng_, nn::kCriticHeadGain);
  if (use_discriminator) {
    disc_ = std::make_unique<nn::Mlp<float>>(LayerSizes(
        obs_dim + kFlightDim + alloc_dim, config.network().hidden(), config.network().layers(), 1));
    disc_->InitOrthogonal(rng_, 1.0);
    disc_adam_ = std::make_unique<nn::Adam<float>>(disc_->num_params(), AdamFrom(config.network()));
  }
  dlog_std_.resize(kFlightDim);
}

std::vector<Agent::NetworkRef> Agent::Networks() {
  std::vector<NetworkRef> out = {{"flight", &actor_.flight(), &flight_adam_},
                                 {"alloc", &actor_.alloc(), &alloc_adam_},
                                 {"critic", &critic_, &critic_adam_}};
  if (disc_) out.push_back({"discriminator", disc_.get(), disc_adam_.get()});
  return out;
}

void Agent::SetLearningRate(double lr) {
  for (auto* adam : {&flight_adam_, &log_std_adam_, &alloc_adam_, &critic_adam_}) adam->set_lr(lr);
  if (disc_adam_) disc_adam_->set_lr(lr);
}

void Agent::Assemble(const std::vector<const Trajectory*>& batch) {
  steps_ = batch.front()->steps;
  episodes_ = 0;
  for (const Trajectory* t : batch) {
    if (t->steps != steps_ || t->obs_dim != obs_dim_ || t->alloc_dim != alloc_dim_) {
      throw std::invalid_argument("agent update: trajectories of different shapes in one batch");
    }
    episodes_ += t->replicas;
  }
  if (episodes_ != episodes_per_update_) {
    throw std::invalid_argument("agent update: batch holds " + std::to_string(episodes_) +
                                " episodes, expected " + std::to_string(episodes_per_update_));
  }
  n_ = episodes_ * steps_;
  obs_.resize(obs_dim_, n_);
  a1_.resize(kFlightDim, n_);
  a2_.resize(alloc_dim_, n_);
  logp1_old_.resize(n_);
  logp2_old_.resize(n_);
  reward_.resize(n_);
  done_.assign(n_, 0);
  int e0 = 0;
  for (const Trajectory* tr : batch) {
    const int reps = tr->replicas;
    for (int r = 0; r < reps; ++r) {
      for (int t = 0; t < steps_; ++t) {
        const int src = t * reps + r, dst = (e0 + r) * steps_ + t;
        obs_.col(dst) = Eigen::Map<const Eigen::VectorXf>(&tr->obs[src * obs_dim_], obs_dim_);
        a1_.col(dst) = Eigen::Map<const Eigen::VectorXf>(&tr->a1[src * kFlightDim], kFlightDim);
        a2_.col(dst) = Eigen::Map<const Eigen::VectorXf>(&tr->a2[src * alloc_dim_], alloc_dim_);
        logp1_old_[dst] = tr->logp_flight[src];
        logp2_old_[dst] = tr->logp_alloc[src];
        reward_[dst] = tr->reward[src];
        done_[dst] = t == steps_ - 1 ? 1 : 0;  // every episode is complete
      }
    }
    e0 += reps;
  }
}

void Agent::TrainDiscriminator(const ExpertBuffer& expert, UpdateStats* stats) {
  const int in_dim = obs_dim_ + kFlightDim + alloc_dim_;
  // Agent pairs (o, clip(a1), a2), observations through the policy's normaliser.
  disc_in_.resize(in_dim, n_);
  disc_in_.topRows(obs_dim_) = obs_n_;
  disc_in_.middleRows(obs_dim_, kFlightDim) = a1_.cwiseMax(-1.0f).cwiseMin(1.0f);
  disc_in_.bottomRows(alloc_dim_) = a2_;
  // As many expert pairs.
  Eigen::MatrixXf eo, ea1, ea2;
  expert.Sample(rng_, n_, &eo, &ea1, &ea2);
  actor_.obs_norm().Normalize(eo, &expert_obs_n_);
  Eigen::MatrixXf expert_in(in_dim, n_);
  expert_in.topRows(obs_dim_) = expert_obs_n_;
  expert_in.middleRows(obs_dim_, kFlightDim) = ea1;
  expert_in.bottomRows(alloc_dim_) = ea2;

  const config::Gail& g = config_.gail();
  const bool skip = [&] {
    if (g.skip_accuracy() >= 1.0) return false;
    Eigen::RowVectorXf le = disc_->Forward(expert_in).row(0);
    Eigen::RowVectorXf la = disc_->Forward(disc_in_).row(0);
    return DiscriminatorLoss<float>(le, la, &mb_de_, &mb_da_).accuracy > g.skip_accuracy();
  }();
  const int parts = config_.ppo().minibatches();
  int steps = 0;
  perm_.resize(n_);
  std::iota(perm_.begin(), perm_.end(), 0);
  for (int epoch = 0; epoch < g.epochs() && !skip; ++epoch) {
    Shuffle(perm_, rng_);
    for (int k = 0; k < parts; ++k) {
      const auto [begin, end] = Chunk(n_, parts, k);
      const int m = end - begin;
      // [expert | agent] as one 2m-column batch: one forward and one backward.
      mb_mix_.resize(in_dim, 2 * m);
      for (int i = 0; i < m; ++i) {
        mb_mix_.col(i) = expert_in.col(begin + i);
        mb_mix_.col(m + i) = disc_in_.col(perm_[begin + i]);
      }
      disc_->ZeroGrad();
      const auto logits = disc_->Forward(mb_mix_);
      mb_ent_ = logits.row(0);
      const DiscriminatorStats ds =
          DiscriminatorLoss<float>(mb_ent_.head(m), mb_ent_.tail(m), &mb_de_, &mb_da_);
      mb_w_.resize(2 * m);
      mb_w_ << mb_de_, mb_da_;
      disc_->Backward(mb_mix_, mb_w_);
      if (g.gradient_penalty() > 0) {
        // On random interpolates of the expert and agent pairs (Gulrajani et al. 2017).
        mb_expert_.resize(in_dim, m);
        for (int i = 0; i < m; ++i) {
          const float u = static_cast<float>(rng_.Uniform());
          mb_expert_.col(i) = u * mb_mix_.col(i) + (1.0f - u) * mb_mix_.col(m + i);
        }
        disc_->AccumulateGradientPenalty(mb_expert_, static_cast<float>(g.gradient_penalty()));
      }
      nn::ClipGradNorm<float>({disc_->grads()}, config_.network().max_grad_norm());
      disc_adam_->Step(disc_->params(), disc_->grads());
      stats->disc_loss += ds.loss;
      stats->disc_accuracy += ds.accuracy;
      stats->disc_expert_d += ds.expert_d;
      stats->disc_agent_d += ds.agent_d;
      ++steps;
    }
  }
  if (steps > 0) {
    stats->disc_loss /= steps;
    stats->disc_accuracy /= steps;
    stats->disc_expert_d /= steps;
    stats->disc_agent_d /= steps;
  } else {
    stats->disc_steps_skipped = 1;
  }
}

void Agent::ComputeAdvantages(double alpha, UpdateStats* stats) {
  const config::Ppo& ppo = config_.ppo();
  stats->extrinsic_reward = Mean(reward_);
  // r_M = r_E + alpha r_I, r_I = log D clipped below (or -log(1 - D) clipped above).
  if (disc_ && alpha > 0) {
    const auto logits = disc_->Forward(disc_in_);
    const double clip = config_.gail().reward_clip();
    double sum = 0;
    for (int i = 0; i < n_; ++i) {
      const double l = logits(0, i);
      const double r_i = config_.gail().reward_form() == config::REWARD_LOG_D
                             ? std::max(LogSigmoid(l), clip)
                             : std::min(-LogSigmoid(-l), -clip);
      sum += r_i;
      reward_[i] += static_cast<float>(alpha * r_i);
    }
    stats->intrinsic_reward = sum / n_;
  }
  stats->alpha = alpha;
  // Return scaling (SB3 VecNormalize's reward normalisation), stepping episodes in time order.
  if (ppo.scale_returns()) {
    std::vector<double> r(episodes_);
    std::vector<std::uint8_t> d(episodes_);
    for (int t = 0; t < steps_; ++t) {
      for (int e = 0; e < episodes_; ++e) {
        r[e] = reward_[e * steps_ + t];
        d[e] = done_[e * steps_ + t];
      }
      return_scaler_.Update({r.data(), r.size()}, {d.data(), d.size()});
    }
    for (int i = 0; i < n_; ++i) reward_[i] = static_cast<float>(return_scaler_.Scale(reward_[i]));
  }
  values_ = critic_.Forward(obs_n_).row(0);
  adv_.resize(n_);
  for (int e = 0; e < episodes_; ++e) {
    const int o = e * steps_;
    GaeAdvantages<float>(&reward_[o], &values_[o], &done_[o], steps_, ppo.gamma(), ppo.gae_lambda(),
                         &adv_[o]);
  }
  returns_ = adv_ + values_;
  // Explained variance of the critic before this update: 1 - Var(R - V) / Var(R).
  const Eigen::RowVectorXd ret = returns_.cast<double>(), res = ret - values_.cast<double>();
  const double var_ret = (ret.array() - ret.mean()).square().mean();
  const double var_res = (res.array() - res.mean()).square().mean();
  stats->explained_variance = var_ret > 0 ? 1.0 - var_res / var_ret : 0.0;
}

void Agent::Gather(const std::vector<int>& idx, int begin, int count) {
  mb_obs_.resize(obs_dim_, count);
  mb_a1_.resize(kFlightDim, count);
  mb_a2_.resize(alloc_dim_, count);
  mb_logp1_old_.resize(count);
  mb_logp2_old_.resize(count);
  mb_adv_.resize(count);
  mb_ret_.resize(count);
  for (int i = 0; i < count; ++i) {
    const int j = idx[begin + i];
    mb_obs_.col(i) = obs_n_.col(j);
    mb_a1_.col(i) = a1_.col(j);
    mb_a2_.col(i) = a2_.col(j);
    mb_logp1_old_[i] = logp1_old_[j];
    mb_logp2_old_[i] = logp2_old_[j];
    mb_adv_[i] = adv_[j];
    mb_ret_[i] = returns_[j];
  }
  // Advantage normalisation per minibatch.
  const float mean = mb_adv_.mean();
  const float std = std::sqrt((mb_adv_.array() - mean).square().mean());
  mb_adv_ = (mb_adv_.array() - mean) / (std + 1e-8f);
}

void Agent::PpoEpochs(UpdateStats* stats) {
  const config::Ppo& ppo = config_.ppo();
  const double max_norm = config_.network().max_grad_norm();
  const int parts = ppo.minibatches();
  perm_.resize(n_);
  std::iota(perm_.begin(), perm_.end(), 0);
  int steps = 0;
  // Early stopping per policy (CleanRL's target_kl): a policy whose epoch-mean approx-KL passes
  // 1.5 x target takes no more steps in this update; the other policy and the critic go on.
  const double kl_limit = ppo.target_kl() > 0 ? 1.5 * ppo.target_kl() : INFINITY;
  bool flight_on = true, alloc_on = true;
  int flight_steps = 0, alloc_steps = 0;
  const float min_log_std = static_cast<float>(config_.network().min_log_std());
  for (int epoch = 0; epoch < ppo.epochs(); ++epoch) {
    Shuffle(perm_, rng_);
    double epoch_kl_flight = 0, epoch_kl_alloc = 0;
    for (int k = 0; k < parts; ++k, ++steps) {
      const auto [begin, end] = Chunk(n_, parts, k);
      const int m = end - begin;
      Gather(perm_, begin, m);

      if (flight_on) {
        // Flight policy: clipped surrogate on its own ratio, minus c_ent H of the Gaussian.
        nn::Mlp<float>& flight = actor_.flight();
        Eigen::VectorXf& log_std = actor_.log_std();
        const auto mean = flight.Forward(mb_obs_);
        nn::DiagGaussian<float>::LogProb(mean, log_std, mb_a1_, &mb_logp_);
        const SurrogateStats s1 =
            ClippedSurrogate<float>(mb_logp_, mb_logp1_old_, mb_adv_, ppo.clip_epsilon(), &mb_w_);
        nn::DiagGaussian<float>::LogProbGrad(mean, log_std, mb_a1_, mb_w_, &mb_dmean_, &dlog_std_);
        dlog_std_.array() -= static_cast<float>(ppo.entropy_coef_flight());  // dH/dlog_std = 1
        flight.ZeroGrad();
        flight.Backward(mb_obs_, mb_dmean_);
        stats->grad_norm_flight +=
            nn::ClipGradNorm<float>({flight.grads(), SpanOf(dlog_std_)}, max_norm);
        flight_adam_.Step(flight.params(), flight.grads());
        log_std_adam_.Step(SpanOf(log_std), SpanOf(dlog_std_));
        log_std = log_std.cwiseMax(min_log_std);
        stats->policy_loss_flight += s1.loss;
        stats->approx_kl_flight += s1.approx_kl;
        stats->clip_fraction_flight += s1.clip_fraction;
        epoch_kl_flight += s1.approx_kl / parts;
        ++flight_steps;
      }

      if (alloc_on) {
        // Allocation policy: the same on the Dirichlet.
        nn::Mlp<float>& alloc = actor_.alloc();
        const auto z = alloc.Forward(mb_obs_);
        // Log-prob and entropy in one pass over the special functions (they dominate here).
        nn::Dirichlet<float>::LogProbEntropy(z, mb_a2_, &mb_logp_, &mb_ent_);
        const SurrogateStats s2 =
            ClippedSurrogate<float>(mb_logp_, mb_logp2_old_, mb_adv_, ppo.clip_epsilon(), &mb_w_);
        mb_went_.setConstant(m, static_cast<float>(-ppo.entropy_coef_alloc() / m));
        nn::Dirichlet<float>::LogProbEntropyGrad(z, mb_a2_, mb_w_, mb_went_, &mb_dz_);
        alloc.ZeroGrad();
        alloc.Backward(mb_obs_, mb_dz_);
        stats->grad_norm_alloc += nn::ClipGradNorm<float>({alloc.grads()}, max_norm);
        alloc_adam_.Step(alloc.params(), alloc.grads());
        stats->policy_loss_alloc += s2.loss;
        stats->approx_kl_alloc += s2.approx_kl;
        stats->clip_fraction_alloc += s2.clip_fraction;
        stats->entropy_alloc += Mean(mb_ent_);
        epoch_kl_alloc += s2.approx_kl / parts;
        ++alloc_steps;
      }

      // Critic: MSE to the GAE returns.
      mb_logp_ = critic_.Forward(mb_obs_).row(0);
      stats->value_loss += ValueLoss<float>(mb_logp_, mb_ret_, ppo.value_coef(), &mb_dv_);
      critic_.ZeroGrad();
      critic_.Backward(mb_obs_, mb_dv_);
      stats->grad_norm_critic += nn::ClipGradNorm<float>({critic_.grads()}, max_norm);
      critic_adam_.Step(critic_.params(), critic_.grads());
    }
    if (epoch_kl_flight > kl_limit) flight_on = false;
    if (epoch_kl_alloc > kl_limit) alloc_on = false;
  }
  auto average = [](std::initializer_list<double*> values, int n) {
    for (double* v : values) *v /= std::max(n, 1);
  };
  average({&stats->policy_loss_flight, &stats->approx_kl_flight, &stats->clip_fraction_flight,
           &stats->grad_norm_flight},
          flight_steps);
  average({&stats->policy_loss_alloc, &stats->approx_kl_alloc, &stats->clip_fraction_alloc,
           &stats->entropy_alloc, &stats->grad_norm_alloc},
          alloc_steps);
  average({&stats->value_loss, &stats->grad_norm_critic}, steps);
  stats->flight_epochs = static_cast<double>(flight_steps) / parts;
  stats->alloc_epochs = static_cast<double>(alloc_steps) / parts;
  stats->entropy_flight = nn::DiagGaussian<float>::Entropy(actor_.log_std());
}

UpdateStats Agent::Update(const std::vector<const Trajectory*>& batch, const ExpertBuffer* expert,
                          double alpha) {
  if (batch.empty()) throw std::invalid_argument("agent update: empty batch");
  UpdateStats stats;
  Assemble(batch);
  stats.samples = n_;
  nn::RunningMeanStd& norm = actor_.obs_norm();
  const bool normalize = config_.ppo().normalize_observations();
  // The first batch seeds the statistics; afterwards they are updated after the PPO epochs, so
  // the epochs see the same normalisation the behaviour policy acted with.
  const bool seeded_now = normalize && norm.count() == 0;
  if (seeded_now) norm.Update(obs_);
  norm.Normalize(obs_, &obs_n_);
  if (disc_ && expert && expert->size() > 0) TrainDiscriminator(*expert, &stats);
  ComputeAdvantages(disc_ && expert && expert->size() > 0 ? alpha : 0.0, &stats);
  PpoEpochs(&stats);
  if (normalize && !seeded_now) norm.Update(obs_);  // every sample counted once
  ++version_;
  return stats;
}

}  // namespace uavmec::rl
