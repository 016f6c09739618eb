// DPPOIL (docs/model.md section 8): PPO whose reward is shaped by a GAIL discriminator trained on
// the heuristic Expert's pairs, r_M = r_E + alpha r_I, with alpha on its schedule (constant, or
// linear decay to 0 over gail.alpha_decay_fraction of run.episodes).
//
// Reading map: Ppo::Update runs each agent's PPO steps; between assembling the batch and scaling
// the rewards it calls ShapeRewards, which trains the agent's discriminator on the batch against
// its expert buffer and adds alpha r_I. The discriminator is checkpointed after the agent's PPO
// networks, the expert buffer in the agent's `expert` (a resumed learner needs no expert
// generator; a checkpoint without one, from an older build, is refilled by it).
#pragma once

#include <memory>
#include <vector>

#include "rl/expert_buffer.h"
#include "rl/gail.h"
#include "rl/ppo.h"

namespace uavmec::rl {

class Dppoil : public Ppo {
 public:
  // PPO's actor: the discriminator only shapes the rewards it learns from.
  static constexpr ActorKind kActorKind = ActorKind::kStochastic;

  Dppoil(const config::RunConfig& config, const AgentLayout& layout);

  ActorKind actor_kind() const override { return kActorKind; }
  bool needs_expert() const override { return true; }
  bool expert_ready() const override;
  int AddExpertSamples(int agent, const ExpertSamples& samples) override;
  ExpertFill expert_fill() const override;
  void Save(checkpoint::Checkpoint* ckpt) const override;
  void Restore(const checkpoint::Checkpoint& ckpt) override;
  std::vector<std::string> MetricNames() const override;

  // The intrinsic-reward scale after `episodes` world episodes of `total`.
  double Alpha(std::int64_t episodes, std::int64_t total) const;

 protected:
  void ShapeRewards(int agent_index, PpoAgent& agent, const TrainingProgress& progress,
                    UpdateStats* stats) override;
  std::vector<NetworkState> ExtraNetworks(int agent) const override;

 private:
  std::vector<std::unique_ptr<GailDiscriminator>> discriminators_;
  std::vector<std::unique_ptr<ExpertBuffer>> expert_;
};

}  // namespace uavmec::rl
