#include "sim/world.h"

namespace uavmec::sim {

World::World(const SimParams& params, const Layout& layout, int replicas)
    : params_(params), replicas_(replicas) {
  const int n = params.num_uavs;
  subs_.reserve(n);
  for (int u = 0; u < n; ++u) subs_.emplace_back(params, layout, u, replicas);
  positions_.resize(static_cast<std::size_t>(n) * replicas * 2);
  episode_ids_.resize(replicas);
  obs_.assign(n, std::vector<float>(static_cast<std::size_t>(params.ObsDim()) * replicas));
  a1_.assign(n, std::vector<float>(2 * replicas));
  a2_.assign(n, std::vector<float>(static_cast<std::size_t>(params.AllocDim()) * replicas));
  reward_.assign(n, std::vector<float>(replicas));
  terms_.assign(n, std::vector<float>(kNumRewardTerms * replicas));
}

void World::GatherPositions() {
  for (int u = 0; u < num_uavs(); ++u) {
    for (int r = 0; r < replicas_; ++r) {
      const Point& p = subs_[u].position(r);
      positions_[(u * replicas_ + r) * 2] = p[0];
      positions_[(u * replicas_ + r) * 2 + 1] = p[1];
    }
  }
}

void World::Reset(std::uint64_t run_seed, std::int64_t first_episode) {
  for (int r = 0; r < replicas_; ++r) episode_ids_[r] = first_episode + r;
  for (auto& s : subs_) s.Reset(run_seed, episode_ids_.data());
  GatherPositions();
}

void World::Observe() {
  for (int u = 0; u < num_uavs(); ++u) subs_[u].Observe(positions_.data(), obs(u));
}

void World::Step() {
  for (int u = 0; u < num_uavs(); ++u) subs_[u].Step(a1(u), a2(u));
  GatherPositions();
  for (int u = 0; u < num_uavs(); ++u) {
    subs_[u].FinishSlot(positions_.data(), &reward_[u][0], &terms_[u][0]);
  }
}

}  // namespace uavmec::sim
