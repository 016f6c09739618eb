#include "rl/ddpg.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "rl/ppo_util.h"

namespace uavmec::rl {

std::vector<std::string> OffPolicyMetricNames() {
  return {"critic_loss",      "actor_q",        "grad_norm_actor",
          "grad_norm_critic", "gradient_steps", "replay_size"};
}

int GradientSteps(const config::Ddpg& ddpg, std::int64_t transitions) {
  return std::max(1, static_cast<int>(std::lround(ddpg.gradient_steps_ratio() *
                                                  static_cast<double>(transitions))));
}

Ddpg::Ddpg(const config::RunConfig& config, const AgentLayout& layout)
    : config_(config), layout_(layout) {
  const int action_dim = kFlightDim + layout.alloc_dim;
  for (int a = 0; a < layout.num_agents(); ++a) {
    learners_.push_back(
        std::make_unique<DeterministicLearner>(config, layout.obs_dim, layout.alloc_dim,
                                               layout.obs_dim + action_dim, AgentSeed(config, a)));
    replay_.push_back(std::make_unique<ReplayBuffer>(layout.obs_dim, action_dim, 1,
                                                     config.ddpg().replay_capacity()));
  }
  scratch_.resize(layout.num_agents());
}

std::int64_t Ddpg::max_policy_lag() const { return std::numeric_limits<std::int64_t>::max() / 2; }

UpdateStats Ddpg::Train(int agent, const std::vector<const Trajectory*>& batch) {
  DeterministicLearner& learner = *learners_[agent];
  ReplayBuffer& replay = *replay_[agent];
  Scratch& s = scratch_[agent];
  const config::Ddpg& ddpg = config_.ddpg();
  const int od = layout_.obs_dim, ad = learner.action_dim();
  nn::RunningMeanStd& norm = learner.actor().obs_norm();
  std::int64_t transitions = 0;
  std::vector<float> action(ad);
  for (const Trajectory* t : batch) {
    if (config_.ppo().normalize_observations()) {
      norm.Update(Eigen::Map<const Eigen::MatrixXf>(t->obs.data(), od, t->agent_steps()));
    }
    // Episode by episode, slot by slot, so o' of a transition is the next one in the ring.
    for (int r = 0; r < t->replicas; ++r) {
      for (int slot = 0; slot < t->slots; ++slot) {
        const int c = slot * t->replicas + r;
        std::copy_n(&t->flight[c * kFlightDim], kFlightDim, action.data());
        std::copy_n(&t->alloc[c * t->alloc_dim], t->alloc_dim, action.data() + kFlightDim);
        replay.Append(&t->obs[c * od], action.data(), &t->reward[c], t->done[c] != 0);
      }
    }
    transitions += t->agent_steps();
  }
  const std::int64_t warmup =
      config_.exploration().warmup_transitions() * (layout_.share ? layout_.num_uavs : 1);
  const int b = ddpg.minibatch();
  const int steps =
      replay.size() >= std::max<std::int64_t>(warmup, b) ? GradientSteps(ddpg, transitions) : 0;
  double critic_loss = 0, actor_q = 0, grad_actor = 0, grad_critic = 0;
  const float gamma = static_cast<float>(ddpg.gamma());
  const float scale = static_cast<float>(ddpg.reward_scale());
  for (int step = 0; step < steps; ++step) {
    replay.Sample(learner.rng(), b, &s.idx);
    s.obs.resize(od, b);
    s.next_obs.resize(od, b);
    s.x.resize(od + ad, b);
    for (int i = 0; i < b; ++i) {
      const std::int64_t j = s.idx[i];
      const bool done = replay.done(j);
      s.obs.col(i) = Eigen::Map<const Eigen::VectorXf>(replay.obs(j), od);
      // A terminal transition's o' is masked out below; its own o keeps the input finite.
      s.next_obs.col(i) =
          Eigen::Map<const Eigen::VectorXf>(done ? replay.obs(j) : replay.obs(replay.Next(j)), od);
      s.x.col(i).tail(ad) = Eigen::Map<const Eigen::VectorXf>(replay.action(j), ad);
    }
    norm.Normalize(s.obs, &s.obs_n);
    norm.Normalize(s.next_obs, &s.next_obs_n);
    learner.ActTarget(s.next_obs_n, &s.next_action);
    s.next_x.resize(od + ad, b);
    s.next_x.topRows(od) = s.next_obs_n;
    s.next_x.bottomRows(ad) = s.next_action;
    const Eigen::RowVectorXf& next_q = learner.TargetQ(s.next_x);
    s.y.resize(b);
    for (int i = 0; i < b; ++i) {
      const std::int64_t j = s.idx[i];
      // y = scale r + gamma (1 - done) Q'(o', mu'(o')).
      s.y[i] = scale * replay.reward(j)[0] + (replay.done(j) ? 0.0f : gamma * next_q[i]);
    }
    s.x.topRows(od) = s.obs_n;
    critic_loss += learner.CriticStep(s.x, s.y, &grad_critic);
    actor_q += learner.ActorStep(s.obs_n, &s.x, od, &grad_actor);
    learner.Polyak(ddpg.tau());
  }
  return OffPolicyStats(critic_loss, actor_q, grad_actor, grad_critic, steps, replay.size(),
                        transitions);
}

std::vector<UpdateStats> Ddpg::Update(const Round& round, const ParallelFor& parallel) {
  std::vector<UpdateStats> out(round.batches.size());
  for (const Round::Batch& b : round.batches) {
    learners_[b.agent]->ScheduleLearningRates(config_, round.progress);
  }
  parallel(static_cast<int>(round.batches.size()),
           [&](int i) { out[i] = Train(round.batches[i].agent, round.batches[i].trajectories); });
  return out;
}

ActorWeights Ddpg::Weights(int agent, int uav, std::int64_t version) const {
  return learners_.at(agent)->actor().ExportWeights(uav, version);
}

void Ddpg::Save(checkpoint::Checkpoint* ckpt) const {
  for (int a = 0; a < static_cast<int>(learners_.size()); ++a) {
    learners_[a]->Save(ckpt->mutable_agents(a));
    if (config_.ddpg().checkpoint_replay()) {
      replay_[a]->Save(ckpt->mutable_algorithm_state()->add_replays());
    }
  }
}

void Ddpg::Restore(const checkpoint::Checkpoint& ckpt) {
  const auto& replays = ckpt.algorithm_state().replays();
  if (!replays.empty() && replays.size() != static_cast<int>(replay_.size())) {
    throw std::invalid_argument("checkpoint: holds " + std::to_string(replays.size()) +
                                " replay buffers, this run has " + std::to_string(replay_.size()) +
                                " agents");
  }
  for (int a = 0; a < static_cast<int>(learners_.size()); ++a) {
    const std::string who = "agent " + std::to_string(a);
    learners_[a]->Restore(ckpt.agents(a), who);
    // Without a stored buffer (ddpg.checkpoint_replay false) the resumed learner refills it.
    if (!replays.empty()) replay_[a]->Load(replays[a], who);
  }
}

}  // namespace uavmec::rl
