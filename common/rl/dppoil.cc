#include "rl/dppoil.h"

#include <algorithm>

namespace uavmec::rl {

Dppoil::Dppoil(const config::RunConfig& config, const AgentLayout& layout) : Ppo(config, layout) {
  const int capacity =
      config.gail().expert_buffer_episodes() * layout.slots * (layout.share ? layout.num_uavs : 1);
  for (auto& agent : agents_) {
    // From the agent's stream, after its actor and critic.
    discriminators_.push_back(std::make_unique<GailDiscriminator>(config, layout.obs_dim,
                                                                  layout.alloc_dim, agent->rng()));
    expert_.push_back(std::make_unique<ExpertBuffer>(layout.obs_dim, layout.alloc_dim, capacity));
  }
}

bool Dppoil::expert_ready() const {
  return std::all_of(expert_.begin(), expert_.end(), [](const auto& b) { return b->full(); });
}

int Dppoil::AddExpertSamples(int agent, const ExpertSamples& samples) {
  return expert_.at(agent)->Add(samples);
}

ExpertFill Dppoil::expert_fill() const {
  ExpertFill fill;
  for (const auto& b : expert_) {
    fill.samples += b->size();
    fill.capacity += b->capacity();
  }
  return fill;
}

void Dppoil::Save(checkpoint::Checkpoint* ckpt) const {
  Ppo::Save(ckpt);
  for (int a = 0; a < static_cast<int>(expert_.size()); ++a) {
    expert_[a]->Save(ckpt->mutable_agents(a)->mutable_expert());
  }
}

void Dppoil::Restore(const checkpoint::Checkpoint& ckpt) {
  Ppo::Restore(ckpt);
  for (int a = 0; a < static_cast<int>(expert_.size()); ++a) {
    if (ckpt.agents(a).has_expert()) {
      expert_[a]->Restore(ckpt.agents(a).expert(), "agent " + std::to_string(a));
    }
  }
}

std::vector<std::string> Dppoil::MetricNames() const {
  std::vector<std::string> names = PpoMetricNames();
  for (const char* n : {"disc_loss", "disc_accuracy", "disc_expert_d", "disc_agent_d",
                        "intrinsic_reward", "alpha"}) {
    names.push_back(n);
  }
  return names;
}

double Dppoil::Alpha(std::int64_t episodes, std::int64_t total) const {
  const config::Gail& g = config_.gail();
  if (g.alpha_schedule() == config::ALPHA_CONSTANT) return g.alpha();
  const double horizon = g.alpha_decay_fraction() * static_cast<double>(total);
  if (horizon <= 0) return 0.0;
  return g.alpha() * std::max(0.0, 1.0 - static_cast<double>(episodes) / horizon);
}

void Dppoil::ShapeRewards(int agent_index, PpoAgent& agent, const TrainingProgress& progress,
                          UpdateStats* stats) {
  GailDiscriminator& disc = *discriminators_[agent_index];
  const ExpertBuffer& expert = *expert_[agent_index];
  if (config_.network().anneal_learning_rate()) {
    disc.SetLearningRate(AnnealedLearningRate(config_.network().learning_rate(), progress));
  }
  DiscriminatorFigures d;
  double alpha = 0, intrinsic = 0;
  // Without expert pairs (a learner started before its expert generator) it is plain PPO.
  if (expert.size() > 0) {
    d = disc.Train(agent.raw_obs(), agent.obs_normalized(), agent.flight(), agent.alloc(), expert,
                   agent.actor().obs_norm(), agent.rng());
    alpha = Alpha(progress.episodes, progress.total_episodes);
    if (alpha > 0) intrinsic = disc.AddIntrinsicReward(alpha, &agent.reward());
  }
  stats->Set("disc_loss", d.loss);
  stats->Set("disc_accuracy", d.accuracy);
  stats->Set("disc_expert_d", d.expert_d);
  stats->Set("disc_agent_d", d.agent_d);
  stats->Set("intrinsic_reward", intrinsic);
  stats->Set("alpha", alpha);
  // Not metrics columns: what the FLOP count needs to know of the discriminator's work.
  stats->Set("disc_epochs", d.epochs);
  stats->Set("disc_skip_checked", d.skip_checked ? 1.0 : 0.0);
}

std::vector<NetworkState> Dppoil::ExtraNetworks(int agent) const {
  return {discriminators_.at(agent)->Network()};
}

}  // namespace uavmec::rl
