#include "rl/mappo.h"

#include <map>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "nn/init.h"
#include "rl/losses.h"
#include "rl/ppo_util.h"
#include "rl/worlds.h"

namespace uavmec::rl {

Mappo::Mappo(const config::RunConfig& config, const AgentLayout& layout)
    : config_(config),
      layout_(layout),
      critic_(LayerSizes(layout.num_uavs * layout.obs_dim, config.mappo().critic_hidden(),
                         config.network().layers(), layout.num_uavs)),
      critic_adam_(critic_.num_params(), AdamFrom(config.network())),
      joint_norm_(layout.num_uavs * layout.obs_dim),
      critic_rng_(HashSeed({config.run().seed(), 0xc3171cu})) {
  for (int a = 0; a < layout.num_agents(); ++a) {
    agents_.push_back(std::make_unique<PpoAgent>(config, layout.obs_dim, layout.alloc_dim,
                                                 layout.episodes_per_update(),
                                                 /*own_critic=*/false, AgentSeed(config, a)));
  }
  critic_.InitOrthogonal(critic_rng_, nn::kCriticHeadGain);
}

void Mappo::JoinWorlds(const Round& round) {
  const int n = layout_.num_uavs, obs_dim = layout_.obs_dim;
  const int replicas = layout_.replicas, slots = layout_.slots;
  const JoinedWorlds joined = rl::JoinWorlds(round, n);
  const auto& members = joined.members;
  const int worlds = static_cast<int>(members.size());
  joint_columns_ = worlds * replicas * slots;
  joint_obs_.resize(n * obs_dim, joint_columns_);
  for (int w = 0; w < worlds; ++w) {
    for (int u = 0; u < n; ++u) {
      const Trajectory& t = *members[w][u];
      for (int r = 0; r < replicas; ++r) {
        for (int s = 0; s < slots; ++s) {
          joint_obs_.block(u * obs_dim, (w * replicas + r) * slots + s, obs_dim, 1) =
              Eigen::Map<const Eigen::VectorXf>(&t.obs[(s * replicas + r) * obs_dim], obs_dim);
        }
      }
    }
  }
  // Each agent column's joint column, in PpoAgent's episode-major batch order.
  sources_.assign(round.batches.size(), {});
  for (std::size_t i = 0; i < round.batches.size(); ++i) {
    auto& sources = sources_[i];
    for (const Trajectory* t : round.batches[i].trajectories) {
      const int w = joined.IndexOf(*t);
      for (int r = 0; r < t->replicas; ++r) {
        for (int s = 0; s < slots; ++s) {
          sources.push_back({(w * replicas + r) * slots + s, t->uav});
        }
      }
    }
  }
}

void Mappo::TrainCritic(double* value_loss, double* grad_norm) {
  const config::Ppo& ppo = config_.ppo();
  const int heads = layout_.num_uavs, parts = ppo.minibatches();
  perm_.resize(joint_columns_);
  std::iota(perm_.begin(), perm_.end(), 0);
  int steps = 0;
  for (int epoch = 0; epoch < ppo.epochs(); ++epoch) {
    Shuffle(perm_, critic_rng_);
    for (int k = 0; k < parts; ++k, ++steps) {
      const auto [begin, end] = Chunk(joint_columns_, parts, k);
      const int m = end - begin;
      mb_obs_.resize(joint_obs_n_.rows(), m);
      mb_targets_.resize(heads, m);
      for (int i = 0; i < m; ++i) {
        mb_obs_.col(i) = joint_obs_n_.col(perm_[begin + i]);
        mb_targets_.col(i) = targets_.col(perm_[begin + i]);
      }
      const auto v = critic_.Forward(mb_obs_);
      // MSE over every head and sample, as one row.
      mb_value_flat_ = Eigen::Map<const Eigen::RowVectorXf>(v.data(), heads * m);
      mb_target_flat_ = Eigen::Map<const Eigen::RowVectorXf>(mb_targets_.data(), heads * m);
      *value_loss +=
          ValueLoss<float>(mb_value_flat_, mb_target_flat_, ppo.value_coef(), &mb_dvalue_flat_);
      mb_dvalue_ = Eigen::Map<const Eigen::MatrixXf>(mb_dvalue_flat_.data(), heads, m);
      critic_.ZeroGrad();
      critic_.Backward(mb_obs_, mb_dvalue_);
      *grad_norm += nn::ClipGradNorm<float>({critic_.grads()}, config_.network().max_grad_norm());
      critic_adam_.Step(critic_.params(), critic_.grads());
    }
  }
  AverageOver({value_loss, grad_norm}, steps);
}

std::vector<UpdateStats> Mappo::Update(const Round& round, const ParallelFor& parallel) {
  const int count = static_cast<int>(round.batches.size());
  if (count != layout_.num_agents()) {
    throw std::logic_error("MAPPO: a round must update every agent");
  }
  if (config_.network().anneal_learning_rate()) {
    const double lr = AnnealedLearningRate(config_.network().learning_rate(), round.progress);
    for (auto& agent : agents_) agent->SetLearningRate(lr);
    critic_adam_.set_lr(lr);
  }
  std::vector<PpoStats> stats(count);
  parallel(count, [&](int i) {
    PpoAgent& agent = *agents_[round.batches[i].agent];
    agent.BeginUpdate(round.batches[i].trajectories, &stats[i]);
    agent.ScaleRewards();
  });
  JoinWorlds(round);
  const bool normalize = config_.ppo().normalize_observations();
  joint_norm_seeded_now_ = normalize && joint_norm_.count() == 0;
  if (joint_norm_seeded_now_) joint_norm_.Update(joint_obs_);
  joint_norm_.Normalize(joint_obs_, &joint_obs_n_);
  values_ = critic_.Forward(joint_obs_n_);
  parallel(count, [&](int i) {
    PpoAgent& agent = *agents_[round.batches[i].agent];
    const auto& sources = sources_[i];
    Eigen::RowVectorXf& v = agent.values();
    v.resize(static_cast<Eigen::Index>(sources.size()));
    for (std::size_t c = 0; c < sources.size(); ++c) {
      v[c] = values_(sources[c].head, sources[c].joint_column);
    }
    agent.ComputeAdvantages(&stats[i]);
  });
  // Each (head, joint column) is one UAV's sample at one slot: exactly one agent column.
  targets_.resize(layout_.num_uavs, joint_columns_);
  for (int i = 0; i < count; ++i) {
    const Eigen::RowVectorXf& ret = agents_[round.batches[i].agent]->returns();
    const auto& sources = sources_[i];
    for (std::size_t c = 0; c < sources.size(); ++c) {
      targets_(sources[c].head, sources[c].joint_column) = ret[c];
    }
  }
  double value_loss = 0, grad_norm = 0;
  parallel(count + 1, [&](int i) {
    if (i < count) {
      agents_[round.batches[i].agent]->Epochs(&stats[i]);
    } else {
      TrainCritic(&value_loss, &grad_norm);
    }
  });
  for (auto& agent : agents_) agent->EndUpdate();
  if (normalize && !joint_norm_seeded_now_) joint_norm_.Update(joint_obs_);
  std::vector<UpdateStats> out;
  for (PpoStats& s : stats) {
    s.value_loss = value_loss;
    s.grad_norm_critic = grad_norm;
    out.push_back(PpoUpdateStats(s));
  }
  return out;
}

ActorWeights Mappo::Weights(int agent, int uav, std::int64_t version) const {
  return agents_.at(agent)->actor().ExportWeights(uav, version);
}

void Mappo::Save(checkpoint::Checkpoint* ckpt) const {
  for (int a = 0; a < static_cast<int>(agents_.size()); ++a) {
    checkpoint::Agent* out = ckpt->mutable_agents(a);
    SaveNetworks(agents_[a]->Networks(), out->mutable_networks());
    agents_[a]->Save(out);
  }
  checkpoint::AlgorithmState* state = ckpt->mutable_algorithm_state();
  // The pointers are to this object's own members; Save changes nothing.
  auto& self = const_cast<Mappo&>(*this);
  SaveNetworks({{"central_critic", &self.critic_, &self.critic_adam_}}, state->mutable_networks());
  SaveStats(joint_norm_, state->add_stats());
  SaveRng(critic_rng_, state->mutable_rng_state());
}

void Mappo::Restore(const checkpoint::Checkpoint& ckpt) {
  const checkpoint::AlgorithmState& state = ckpt.algorithm_state();
  if (state.stats_size() != 1) {
    throw std::invalid_argument("checkpoint: MAPPO's joint observation normaliser is missing");
  }
  LoadNetworks(state.networks(), {{"central_critic", &critic_, &critic_adam_}}, "MAPPO");
  LoadStats(state.stats(0), &joint_norm_, "MAPPO joint observation normaliser");
  LoadRng(state.rng_state(), &critic_rng_, "MAPPO critic");
  for (int a = 0; a < static_cast<int>(agents_.size()); ++a) {
    agents_[a]->Restore(ckpt.agents(a), agents_[a]->Networks(), "agent " + std::to_string(a));
  }
}

}  // namespace uavmec::rl
