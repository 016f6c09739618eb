// The two non-learning policies of docs/model.md: Random (section 9) and the heuristic Expert
// (section 10), the imitation source of DPPOIL.
#pragma once

#include <cstdint>
#include <vector>

#include "base/rng.h"
#include "sim/policy.h"

namespace uavmec::sim {

// Uniform a1 in [-1, 1]^2 and a Dirichlet(1, ..., 1) allocation.
class RandomPolicy : public Policy {
 public:
  RandomPolicy(const SimParams& params, int uav, int replicas);
  void BeginEpisodes(std::uint64_t run_seed, const std::int64_t* episode_ids) override;
  void Act(SubAreaBatch& sub, const float* obs, float* a1, float* a2) override;

 private:
  int uav_, alloc_dim_;
  std::vector<Rng> rng_;
};

// Greedy, myopic heuristic. Target: the SD position of the sub-area maximising the sum of
// fairness x feasible over SDs within R of it, feasibility judged with the rate from that point
// (ties to the lowest SD index). Flight: straight to it, at most d_max. Allocation: f_min / (1 -
// 1e-3) to connected SDs in increasing f_min order while capacity lasts; the remainder is shared
// among the SDs so allocated in proportion to their f_min (decision: docs/model.md section 10: the
// paper leaves "the remainder" unassigned; giving it to the SDs being served shortens their delay
// and is what r_Res pays for); idle only when nothing is allocated. The simplex is smoothed into
// the Dirichlet's support: (1 - 1e-3) a2 + 1e-3 / (S + 1). With expert.kind
// EXPERT_REWARD_ALLOCATION the remainder is split to maximise the slot's r_Res and r_Comp terms.
class ExpertPolicy : public Policy {
 public:
  ExpertPolicy(const SimParams& params, const SubAreaBatch& sub);
  void Act(SubAreaBatch& sub, const float* obs, float* a1, float* a2) override;

  static constexpr double kSmoothing = 1e-3;

 private:
  // expert.kind EXPERT_REWARD_ALLOCATION: frac_ holds each served SD's minimum share; adds
  // `remaining` where the slot's reward terms gain most (or to idle where they would lose).
  void SplitForReward(SubAreaBatch& sub, int r, int connected, double remaining);
  SimParams params_;
  int num_sds_;
  std::vector<double> pair_dist_, pair_rate_;  // [candidate][sd], fixed by the layout
  std::vector<int> by_fmin_;
  std::vector<double> frac_;
  std::vector<double> cost_;  // SplitForReward: each connected SD's D C / (D_max C_max)
};

}  // namespace uavmec::sim
