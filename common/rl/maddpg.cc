#include "rl/maddpg.h"

#include <limits>
#include <stdexcept>

#include "rl/ppo_util.h"
#include "rl/worlds.h"

namespace uavmec::rl {

Maddpg::Maddpg(const config::RunConfig& config, const AgentLayout& layout)
    : config_(config),
      layout_(layout),
      replay_(layout.num_uavs * layout.obs_dim, layout.num_uavs * (kFlightDim + layout.alloc_dim),
              layout.num_uavs, config.ddpg().replay_capacity()),
      rng_(HashSeed({config.run().seed(), 0x3addbcu})) {
  if (layout.share) {
    throw std::invalid_argument(
        "network.share_parameters: MADDPG keeps one critic per UAV; share_parameters must be "
        "false");
  }
  const int n = layout.num_uavs, action_dim = kFlightDim + layout.alloc_dim;
  for (int a = 0; a < n; ++a) {
    learners_.push_back(std::make_unique<DeterministicLearner>(
        config, layout.obs_dim, layout.alloc_dim, n * (layout.obs_dim + action_dim),
        AgentSeed(config, a)));
    learners_.back()->set_preactivation_l2(config.ddpg().maddpg_preactivation_l2());
  }
  obs_.resize(n);
  next_obs_.resize(n);
  obs_n_.resize(n);
  next_obs_n_.resize(n);
  next_action_.resize(n);
  x_own_.resize(n);
  y_.resize(n);
}

std::int64_t Maddpg::max_policy_lag() const { return std::numeric_limits<std::int64_t>::max() / 2; }

std::vector<UpdateStats> Maddpg::Update(const Round& round, const ParallelFor& parallel) {
  const int n = layout_.num_uavs, od = layout_.obs_dim;
  const int ad = kFlightDim + layout_.alloc_dim;
  if (static_cast<int>(round.batches.size()) != n) {
    throw std::logic_error("MADDPG: a round must update every agent");
  }
  const config::Ddpg& ddpg = config_.ddpg();
  for (auto& learner : learners_) learner->ScheduleLearningRates(config_, round.progress);
  for (const Round::Batch& b : round.batches) {
    if (!config_.ppo().normalize_observations()) break;
    for (const Trajectory* t : b.trajectories) {
      learners_[b.agent]->actor().obs_norm().Update(
          Eigen::Map<const Eigen::MatrixXf>(t->obs.data(), od, t->agent_steps()));
    }
  }
  // Joint transitions, world by world, episode by episode, slot by slot.
  const JoinedWorlds joined = JoinWorlds(round, n);
  std::vector<float> obs(n * od), action(n * ad), reward(n);
  std::int64_t transitions = 0;
  for (const auto& world : joined.members) {
    const int replicas = world[0]->replicas, slots = world[0]->slots;
    for (int r = 0; r < replicas; ++r) {
      for (int s = 0; s < slots; ++s) {
        const int c = s * replicas + r;
        for (int u = 0; u < n; ++u) {
          const Trajectory& t = *world[u];
          std::copy_n(&t.obs[c * od], od, &obs[u * od]);
          std::copy_n(&t.flight[c * kFlightDim], kFlightDim, &action[u * ad]);
          std::copy_n(&t.alloc[c * t.alloc_dim], t.alloc_dim, &action[u * ad + kFlightDim]);
          reward[u] = t.reward[c];
        }
        replay_.Append(obs.data(), action.data(), reward.data(), s == slots - 1);
        ++transitions;
      }
    }
  }
  const int b = ddpg.maddpg_minibatch();
  const int steps =
      replay_.size() >= std::max<std::int64_t>(config_.exploration().warmup_transitions(), b)
          ? GradientSteps(ddpg, transitions)
          : 0;
  std::vector<double> critic_loss(n, 0), actor_q(n, 0), grad_actor(n, 0), grad_critic(n, 0);
  const float gamma = static_cast<float>(ddpg.gamma());
  const float scale = static_cast<float>(ddpg.reward_scale());
  for (int step = 0; step < steps; ++step) {
    replay_.Sample(rng_, b, &idx_);
    x_.resize(n * (od + ad), b);
    for (int u = 0; u < n; ++u) {
      obs_[u].resize(od, b);
      next_obs_[u].resize(od, b);
    }
    for (int i = 0; i < b; ++i) {
      const std::int64_t j = idx_[i];
      // A terminal transition's o' is masked out of the target; its own o keeps it finite.
      const std::int64_t next = replay_.done(j) ? j : replay_.Next(j);
      for (int u = 0; u < n; ++u) {
        obs_[u].col(i) = Eigen::Map<const Eigen::VectorXf>(replay_.obs(j) + u * od, od);
        next_obs_[u].col(i) = Eigen::Map<const Eigen::VectorXf>(replay_.obs(next) + u * od, od);
      }
      x_.col(i).tail(n * ad) = Eigen::Map<const Eigen::VectorXf>(replay_.action(j), n * ad);
    }
    parallel(n, [&](int u) {
      const nn::RunningMeanStd& norm = learners_[u]->actor().obs_norm();
      norm.Normalize(obs_[u], &obs_n_[u]);
      norm.Normalize(next_obs_[u], &next_obs_n_[u]);
      learners_[u]->ActTarget(next_obs_n_[u], &next_action_[u]);
    });
    next_x_.resize(n * (od + ad), b);
    for (int u = 0; u < n; ++u) {
      x_.middleRows(u * od, od) = obs_n_[u];
      next_x_.middleRows(u * od, od) = next_obs_n_[u];
      next_x_.middleRows(n * od + u * ad, ad) = next_action_[u];
    }
    parallel(n, [&](int a) {
      DeterministicLearner& learner = *learners_[a];
      const Eigen::RowVectorXf& next_q = learner.TargetQ(next_x_);
      Eigen::RowVectorXf& y = y_[a];
      y.resize(b);
      for (int i = 0; i < b; ++i) {
        const std::int64_t j = idx_[i];
        y[i] = scale * replay_.reward(j)[a] + (replay_.done(j) ? 0.0f : gamma * next_q[i]);
      }
      critic_loss[a] += learner.CriticStep(x_, y, &grad_critic[a]);
      x_own_[a] = x_;
      actor_q[a] += learner.ActorStep(obs_n_[a], &x_own_[a], n * od + a * ad, &grad_actor[a]);
      learner.Polyak(ddpg.tau());
    });
  }
  std::vector<UpdateStats> out;
  for (int a = 0; a < n; ++a) {
    out.push_back(OffPolicyStats(critic_loss[a], actor_q[a], grad_actor[a], grad_critic[a], steps,
                                 replay_.size(), transitions));
  }
  return out;
}

ActorWeights Maddpg::Weights(int agent, int uav, std::int64_t version) const {
  return learners_.at(agent)->actor().ExportWeights(uav, version);
}

void Maddpg::Save(checkpoint::Checkpoint* ckpt) const {
  for (int a = 0; a < static_cast<int>(learners_.size()); ++a) {
    learners_[a]->Save(ckpt->mutable_agents(a));
  }
  checkpoint::AlgorithmState* state = ckpt->mutable_algorithm_state();
  SaveRng(rng_, state->mutable_rng_state());
  if (config_.ddpg().checkpoint_replay()) replay_.Save(state->add_replays());
}

void Maddpg::Restore(const checkpoint::Checkpoint& ckpt) {
  const checkpoint::AlgorithmState& state = ckpt.algorithm_state();
  if (state.replays_size() > 1) {
    throw std::invalid_argument("checkpoint: MADDPG keeps one joint replay buffer, not " +
                                std::to_string(state.replays_size()));
  }
  for (int a = 0; a < static_cast<int>(learners_.size()); ++a) {
    learners_[a]->Restore(ckpt.agents(a), "agent " + std::to_string(a));
  }
  LoadRng(state.rng_state(), &rng_, "MADDPG minibatch");
  if (state.replays_size() == 1) replay_.Load(state.replays(0), "MADDPG joint");
}

}  // namespace uavmec::rl
