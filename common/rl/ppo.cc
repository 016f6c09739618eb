#include "rl/ppo.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "nn/distributions.h"
#include "nn/init.h"
#include "rl/losses.h"
#include "rl/ppo_util.h"

namespace uavmec::rl {

std::vector<std::string> PpoMetricNames() {
  return {"policy_loss_flight",  "policy_loss_alloc",  "value_loss",       "entropy_flight",
          "entropy_alloc",       "approx_kl_flight",   "approx_kl_alloc",  "clip_fraction_flight",
          "clip_fraction_alloc", "explained_variance", "grad_norm_flight", "grad_norm_alloc",
          "grad_norm_critic",    "flight_epochs",      "alloc_epochs"};
}

UpdateStats PpoUpdateStats(const PpoStats& s) {
  UpdateStats u;
  const double values[] = {s.policy_loss_flight, s.policy_loss_alloc,    s.value_loss,
                           s.entropy_flight,     s.entropy_alloc,        s.approx_kl_flight,
                           s.approx_kl_alloc,    s.clip_fraction_flight, s.clip_fraction_alloc,
                           s.explained_variance, s.grad_norm_flight,     s.grad_norm_alloc,
                           s.grad_norm_critic,   s.flight_epochs,        s.alloc_epochs};
  const auto names = PpoMetricNames();
  for (std::size_t i = 0; i < names.size(); ++i) u.Set(names[i], values[i]);
  u.Set("extrinsic_reward", s.extrinsic_reward);
  u.samples = s.samples;
  return u;
}

PpoAgent::PpoAgent(const config::RunConfig& config, int obs_dim, int alloc_dim,
                   int episodes_per_update, bool own_critic, std::uint64_t seed)
    : config_(config),
      obs_dim_(obs_dim),
      alloc_dim_(alloc_dim),
      episodes_per_update_(episodes_per_update),
      actor_(obs_dim, alloc_dim, config.network().hidden(), config.network().layers()),
      flight_adam_(actor_.flight().num_params(), AdamFrom(config.network())),
      log_std_adam_(kFlightDim, AdamFrom(config.network())),
      alloc_adam_(actor_.alloc().num_params(), AdamFrom(config.network())),
      return_scaler_(episodes_per_update, config.ppo().gamma()),
      rng_(seed) {
  actor_.Init(rng_, config.network().initial_log_std());
  if (own_critic) {
    critic_ = std::make_unique<nn::Mlp<float>>(
        LayerSizes(obs_dim, config.network().hidden(), config.network().layers(), 1));
    critic_->InitOrthogonal(rng_, nn::kCriticHeadGain);
    critic_adam_ =
        std::make_unique<nn::Adam<float>>(critic_->num_params(), AdamFrom(config.network()));
  }
  dlog_std_.resize(kFlightDim);
}

void PpoAgent::SetLearningRate(double lr) {
  for (auto* adam : {&flight_adam_, &log_std_adam_, &alloc_adam_}) adam->set_lr(lr);
  if (critic_adam_) critic_adam_->set_lr(lr);
}

void PpoAgent::BeginUpdate(const std::vector<const Trajectory*>& batch, PpoStats* stats) {
  if (batch.empty()) throw std::invalid_argument("agent update: empty batch");
  slots_ = batch.front()->slots;
  episodes_ = 0;
  for (const Trajectory* t : batch) {
    if (t->slots != slots_ || t->obs_dim != obs_dim_ || t->alloc_dim != alloc_dim_) {
      throw std::invalid_argument("agent update: trajectories of different shapes in one batch");
    }
    episodes_ += t->replicas;
  }
  if (episodes_ != episodes_per_update_) {
    throw std::invalid_argument("agent update: batch holds " + std::to_string(episodes_) +
                                " episodes, expected " + std::to_string(episodes_per_update_));
  }
  n_ = episodes_ * slots_;
  obs_.resize(obs_dim_, n_);
  flight_.resize(kFlightDim, n_);
  alloc_.resize(alloc_dim_, n_);
  logp_flight_old_.resize(n_);
  logp_alloc_old_.resize(n_);
  reward_.resize(n_);
  done_.assign(n_, 0);
  int e0 = 0;
  for (const Trajectory* tr : batch) {
    const int reps = tr->replicas;
    for (int r = 0; r < reps; ++r) {
      for (int t = 0; t < slots_; ++t) {
        const int src = t * reps + r, dst = (e0 + r) * slots_ + t;
        obs_.col(dst) = Eigen::Map<const Eigen::VectorXf>(&tr->obs[src * obs_dim_], obs_dim_);
        flight_.col(dst) =
            Eigen::Map<const Eigen::VectorXf>(&tr->flight[src * kFlightDim], kFlightDim);
        alloc_.col(dst) =
            Eigen::Map<const Eigen::VectorXf>(&tr->alloc[src * alloc_dim_], alloc_dim_);
        logp_flight_old_[dst] = tr->logp_flight[src];
        logp_alloc_old_[dst] = tr->logp_alloc[src];
        reward_[dst] = tr->reward[src];
        done_[dst] = t == slots_ - 1 ? 1 : 0;  // every episode is complete
      }
    }
    e0 += reps;
  }
  stats->samples = n_;
  stats->extrinsic_reward = Mean(reward_);
  // Running observation normalisation. The first batch seeds the statistics; afterwards they are
  // updated after the epochs (EndUpdate), so the epochs see the normalisation the behaviour
  // policy acted with.
  nn::RunningMeanStd& norm = actor_.obs_norm();
  normalizer_seeded_now_ = config_.ppo().normalize_observations() && norm.count() == 0;
  if (normalizer_seeded_now_) norm.Update(obs_);
  norm.Normalize(obs_, &obs_n_);
}

void PpoAgent::ScaleRewards() {
  if (!config_.ppo().scale_returns()) return;
  // Return scaling (SB3 VecNormalize's reward normalisation), stepping episodes in time order.
  std::vector<double> r(episodes_);
  std::vector<std::uint8_t> d(episodes_);
  for (int t = 0; t < slots_; ++t) {
    for (int e = 0; e < episodes_; ++e) {
      r[e] = reward_[e * slots_ + t];
      d[e] = done_[e * slots_ + t];
    }
    return_scaler_.Update({r.data(), r.size()}, {d.data(), d.size()});
  }
  for (int i = 0; i < n_; ++i) reward_[i] = static_cast<float>(return_scaler_.Scale(reward_[i]));
}

void PpoAgent::EstimateValues() { values_ = critic_->Forward(obs_n_).row(0); }

void PpoAgent::ComputeAdvantages(PpoStats* stats) {
  const config::Ppo& ppo = config_.ppo();
  if (values_.size() != n_) throw std::logic_error("agent update: values not set for the batch");
  adv_.resize(n_);
  for (int e = 0; e < episodes_; ++e) {
    const int o = e * slots_;
    GaeAdvantages<float>(&reward_[o], &values_[o], &done_[o], slots_, ppo.gamma(), ppo.gae_lambda(),
                         &adv_[o]);
  }
  returns_ = adv_ + values_;
  stats->explained_variance = ExplainedVariance(returns_, values_);
}

void PpoAgent::GatherMinibatch(const std::vector<int>& idx, int begin, int count) {
  mb_obs_.resize(obs_dim_, count);
  mb_flight_.resize(kFlightDim, count);
  mb_alloc_.resize(alloc_dim_, count);
  mb_logp_flight_old_.resize(count);
  mb_logp_alloc_old_.resize(count);
  mb_adv_.resize(count);
  mb_ret_.resize(count);
  for (int i = 0; i < count; ++i) {
    const int j = idx[begin + i];
    mb_obs_.col(i) = obs_n_.col(j);
    mb_flight_.col(i) = flight_.col(j);
    mb_alloc_.col(i) = alloc_.col(j);
    mb_logp_flight_old_[i] = logp_flight_old_[j];
    mb_logp_alloc_old_[i] = logp_alloc_old_[j];
    mb_adv_[i] = adv_[j];
    mb_ret_[i] = returns_[j];
  }
  // Advantage normalisation per minibatch.
  const float mean = mb_adv_.mean();
  const float std = std::sqrt((mb_adv_.array() - mean).square().mean());
  mb_adv_ = (mb_adv_.array() - mean) / (std + 1e-8f);
}

void PpoAgent::Epochs(PpoStats* stats) {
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
      GatherMinibatch(perm_, begin, m);

      if (flight_on) {
        // Flight policy: clipped surrogate on its own ratio, minus c_ent H of the Gaussian.
        nn::Mlp<float>& flight = actor_.flight();
        Eigen::VectorXf& log_std = actor_.log_std();
        const auto mean = flight.Forward(mb_obs_);
        nn::DiagGaussian<float>::LogProb(mean, log_std, mb_flight_, &mb_logp_);
        const SurrogateStats s1 = ClippedSurrogate<float>(mb_logp_, mb_logp_flight_old_, mb_adv_,
                                                          ppo.clip_epsilon(), &mb_dlogp_);
        nn::DiagGaussian<float>::LogProbGrad(mean, log_std, mb_flight_, mb_dlogp_, &mb_dmean_,
                                             &dlog_std_);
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
        nn::Dirichlet<float>::LogProbEntropy(z, mb_alloc_, &mb_logp_, &mb_entropy_, &mb_dirichlet_);
        const SurrogateStats s2 = ClippedSurrogate<float>(mb_logp_, mb_logp_alloc_old_, mb_adv_,
                                                          ppo.clip_epsilon(), &mb_dlogp_);
        mb_dentropy_.setConstant(m, static_cast<float>(-ppo.entropy_coef_alloc() / m));
        nn::Dirichlet<float>::LogProbEntropyGrad(z, mb_alloc_, mb_dlogp_, mb_dentropy_, &mb_dz_,
                                                 &mb_dirichlet_);
        alloc.ZeroGrad();
        alloc.Backward(mb_obs_, mb_dz_);
        stats->grad_norm_alloc += nn::ClipGradNorm<float>({alloc.grads()}, max_norm);
        alloc_adam_.Step(alloc.params(), alloc.grads());
        stats->policy_loss_alloc += s2.loss;
        stats->approx_kl_alloc += s2.approx_kl;
        stats->clip_fraction_alloc += s2.clip_fraction;
        stats->entropy_alloc += Mean(mb_entropy_);
        epoch_kl_alloc += s2.approx_kl / parts;
        ++alloc_steps;
      }

      if (critic_) {
        // Critic: MSE to the GAE returns, on the same minibatch.
        mb_value_ = critic_->Forward(mb_obs_).row(0);
        stats->value_loss += ValueLoss<float>(mb_value_, mb_ret_, ppo.value_coef(), &mb_dvalue_);
        critic_->ZeroGrad();
        critic_->Backward(mb_obs_, mb_dvalue_);
        stats->grad_norm_critic += nn::ClipGradNorm<float>({critic_->grads()}, max_norm);
        critic_adam_->Step(critic_->params(), critic_->grads());
      }
    }
    if (epoch_kl_flight > kl_limit) flight_on = false;
    if (epoch_kl_alloc > kl_limit) alloc_on = false;
  }
  AverageOver({&stats->policy_loss_flight, &stats->approx_kl_flight, &stats->clip_fraction_flight,
               &stats->grad_norm_flight},
              flight_steps);
  AverageOver({&stats->policy_loss_alloc, &stats->approx_kl_alloc, &stats->clip_fraction_alloc,
               &stats->entropy_alloc, &stats->grad_norm_alloc},
              alloc_steps);
  if (critic_) AverageOver({&stats->value_loss, &stats->grad_norm_critic}, steps);
  stats->flight_epochs = static_cast<double>(flight_steps) / parts;
  stats->alloc_epochs = static_cast<double>(alloc_steps) / parts;
  stats->entropy_flight = nn::DiagGaussian<float>::Entropy(actor_.log_std());
}

void PpoAgent::EndUpdate() {
  // Every sample is counted once: the seeding batch is not counted again.
  if (config_.ppo().normalize_observations() && !normalizer_seeded_now_) {
    actor_.obs_norm().Update(obs_);
  }
}

std::vector<NetworkState> PpoAgent::Networks() {
  std::vector<NetworkState> out = {
      {"flight", &actor_.flight(), &flight_adam_, actor_.log_std().data(), kFlightDim},
      {"alloc", &actor_.alloc(), &alloc_adam_}};
  if (critic_) out.push_back({"critic", critic_.get(), critic_adam_.get()});
  return out;
}

void PpoAgent::Save(checkpoint::Agent* out) {
  SaveAdam(log_std_adam_, out->mutable_log_std_adam());
  SaveStats(actor_.obs_norm(), out->mutable_obs_stats());
  SaveStats(return_scaler_.return_stats(), out->mutable_return_stats());
  const auto ret = return_scaler_.returns();
  out->mutable_return_accumulators()->Add(ret.begin(), ret.end());
  SaveRng(rng_, out->mutable_rng_state());
}

void PpoAgent::Restore(const checkpoint::Agent& in, const std::vector<NetworkState>& networks,
                       const std::string& who) {
  if (static_cast<std::size_t>(in.return_accumulators_size()) != return_scaler_.returns().size()) {
    throw std::invalid_argument("checkpoint: " + who + " return accumulators differ in count");
  }
  LoadNetworks(in.networks(), networks, who);
  LoadAdam(in.log_std_adam(), &log_std_adam_, who + " log-std");
  LoadStats(in.obs_stats(), &actor_.obs_norm(), who + " observation normaliser");
  LoadStats(in.return_stats(), &return_scaler_.mutable_return_stats(), who + " return scaler");
  auto ret = return_scaler_.returns();
  std::copy(in.return_accumulators().begin(), in.return_accumulators().end(), ret.begin());
  LoadRng(in.rng_state(), &rng_, who);
}

Ppo::Ppo(const config::RunConfig& config, const AgentLayout& layout)
    : config_(config), layout_(layout) {
  for (int a = 0; a < layout.num_agents(); ++a) {
    agents_.push_back(std::make_unique<PpoAgent>(config, layout.obs_dim, layout.alloc_dim,
                                                 layout.episodes_per_update(),
                                                 /*own_critic=*/true, AgentSeed(config, a)));
  }
}

void Ppo::ScheduleLearningRate(PpoAgent& agent, const TrainingProgress& progress) const {
  if (!config_.network().anneal_learning_rate()) return;
  agent.SetLearningRate(AnnealedLearningRate(config_.network().learning_rate(), progress));
}

std::vector<UpdateStats> Ppo::Update(const Round& round, const ParallelFor& parallel) {
  std::vector<UpdateStats> out(round.batches.size());
  parallel(static_cast<int>(round.batches.size()), [&](int i) {
    const Round::Batch& b = round.batches[i];
    PpoAgent& agent = *agents_.at(b.agent);
    ScheduleLearningRate(agent, round.progress);
    PpoStats stats;
    UpdateStats shaped;
    agent.BeginUpdate(b.trajectories, &stats);
    ShapeRewards(b.agent, agent, round.progress, &shaped);
    agent.ScaleRewards();
    agent.EstimateValues();
    agent.ComputeAdvantages(&stats);
    agent.Epochs(&stats);
    agent.EndUpdate();
    out[i] = PpoUpdateStats(stats);
    for (const auto& [name, value] : shaped.values()) out[i].Set(name, value);
  });
  return out;
}

ActorWeights Ppo::Weights(int agent, int uav, std::int64_t version) const {
  return agents_.at(agent)->actor().ExportWeights(uav, version);
}

void Ppo::Save(checkpoint::Checkpoint* ckpt) const {
  for (int a = 0; a < static_cast<int>(agents_.size()); ++a) {
    checkpoint::Agent* out = ckpt->mutable_agents(a);
    std::vector<NetworkState> nets = agents_[a]->Networks();
    for (const NetworkState& extra : ExtraNetworks(a)) nets.push_back(extra);
    SaveNetworks(nets, out->mutable_networks());
    agents_[a]->Save(out);
  }
}

void Ppo::Restore(const checkpoint::Checkpoint& ckpt) {
  for (int a = 0; a < static_cast<int>(agents_.size()); ++a) {
    std::vector<NetworkState> nets = agents_[a]->Networks();
    for (const NetworkState& extra : ExtraNetworks(a)) nets.push_back(extra);
    agents_[a]->Restore(ckpt.agents(a), nets, "agent " + std::to_string(a));
  }
}

}  // namespace uavmec::rl
