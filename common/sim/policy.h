// A policy acts for one UAV over the E replicas of its sub-area. Heuristic ones live in
// sim/heuristic_policies.h; learned ones (common/rl) implement the same interface.
#pragma once

#include <cstdint>

#include "sim/sub_area.h"

namespace uavmec::sim {

class Policy {
 public:
  virtual ~Policy() = default;
  // Called after SubAreaBatch::Reset with the same ids, so stochastic policies can seed a stream
  // per (seed, episode, uav) and stay independent of batching.
  virtual void BeginEpisodes(std::uint64_t /*run_seed*/, const std::int64_t* /*episode_ids*/) {}
  // Writes a1 (2 x E) and a2 ((S+1) x E), column-major, for the slot about to be stepped.
  virtual void Act(SubAreaBatch& sub, const float* obs, float* a1, float* a2) = 0;
};

}  // namespace uavmec::sim
