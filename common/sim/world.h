// A World composes the N sub-areas of one scenario instance in one process, E replicas each, and
// exchanges the UAV positions between them that a rollout worker would exchange over DDS.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/layout.h"
#include "sim/params.h"
#include "sim/sub_area.h"

namespace uavmec::sim {

class World {
 public:
  World(const SimParams& params, const Layout& layout, int replicas);

  int num_uavs() const { return static_cast<int>(subs_.size()); }
  int replicas() const { return replicas_; }
  const SimParams& params() const { return params_; }
  bool Done() const { return subs_.front().Done(); }
  int slot() const { return subs_.front().slot(); }

  // Replica r plays episode first_episode + r of the run seeded by run_seed.
  void Reset(std::uint64_t run_seed, std::int64_t first_episode);

  // Encodes o_t of every UAV into obs(n).
  void Observe();
  // Applies a1(n), a2(n) of every UAV and finishes the slot; rewards land in reward(n), terms(n).
  void Step();

  SubAreaBatch& sub(int n) { return subs_[n]; }
  const SubAreaBatch& sub(int n) const { return subs_[n]; }
  float* obs(int n) { return &obs_[n][0]; }
  float* a1(int n) { return &a1_[n][0]; }
  float* a2(int n) { return &a2_[n][0]; }
  const float* reward(int n) const { return &reward_[n][0]; }
  const float* terms(int n) const { return &terms_[n][0]; }
  // All UAVs' positions, [uav][replica][x, y]: p_t before Step, p_{t+1} after.
  const double* positions() const { return positions_.data(); }

 private:
  void GatherPositions();

  SimParams params_;
  int replicas_;
  std::vector<SubAreaBatch> subs_;
  std::vector<double> positions_;
  std::vector<std::int64_t> episode_ids_;
  std::vector<std::vector<float>> obs_, a1_, a2_, reward_, terms_;
};

// The slot loop of every player, in process or distributed: plays `world`'s current episodes
// (already reset) to their end. Each slot: Observe, act(i, slot) for each of its UAVs i (which
// writes their actions), Step, then stepped(i, slot) (the slot's rewards and terms are in).
// `world` is a World (all N UAVs in this process) or any type with Done(), slot(), num_uavs(),
// Observe() and Step(), such as the rollout worker's one-UAV view, whose Step exchanges the
// positions with the other workers.
template <typename WorldLike, typename Act, typename Stepped>
void PlayEpisodes(WorldLike& world, Act&& act, Stepped&& stepped) {
  while (!world.Done()) {
    const int slot = world.slot();
    world.Observe();
    for (int i = 0; i < world.num_uavs(); ++i) act(i, slot);
    world.Step();
    for (int i = 0; i < world.num_uavs(); ++i) stepped(i, slot);
  }
}

}  // namespace uavmec::sim
