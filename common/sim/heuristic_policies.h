// The two non-learning policies of docs/model.md: Random (section 9) and the heuristic Expert
// (section 10), the imitation source of DPPOIL.
#pragma once

#include <cstdint>
#include <vector>

#include "base/rng.h"
#include "sim/physics.h"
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
// With expert.route ROUTE_LOOKAHEAD the flight is planned instead over the next few slots against
// its propulsion cost (FlyLookahead).
class ExpertPolicy : public Policy {
 public:
  ExpertPolicy(const SimParams& params, const SubAreaBatch& sub);
  void Act(SubAreaBatch& sub, const float* obs, float* a1, float* a2) override;

  static constexpr double kSmoothing = 1e-3;

 private:
  // The SD position covering the most fairness-weighted feasible tasks; -1 for an empty cell.
  int GreedyTarget(SubAreaBatch& sub, int r) const;
  // expert.route ROUTE_GREEDY: towards GreedyTarget, hovering in an empty cell.
  void FlyGreedy(SubAreaBatch& sub, int r, float* act) const;
  // The flight from `from` to `to` (at most d_max of it) in the learner's encoding.
  void FlyTowards(const Point& from, const Point& to, float* act) const;
  // expert.route ROUTE_LOOKAHEAD: waypoints are the cell's SD positions (nodes 0..n-1) and the
  // UAV's own (node n); bump_ must hold the SDs served this slot.
  void FlyLookahead(SubAreaBatch& sub, int r, float* act);
  // w_off r_Off + w_num r_Num + w_res r_Res of a slot served at a waypoint whose covered SDs,
  // nearest first, are sds[0..count) at those rates: the first S connect, and the allocation's
  // rule (cheapest f_min first, while it fits) decides who is served, on the current tasks.
  double SlotValue(const SubAreaBatch& sub, int r, const int* sds, const double* rates, int count);
  double MoveCost(double distance_m) const;  // w_move r_Move of one slot's flight
  // expert.kind EXPERT_REWARD_ALLOCATION: frac_ holds each served SD's minimum share; adds
  // `remaining` where the slot's reward terms gain most (or to idle where they would lose).
  void SplitForReward(SubAreaBatch& sub, int r, int connected, double remaining);
  SimParams params_;
  Channel channel_;
  int num_sds_;
  std::vector<double> pair_dist_, pair_rate_;  // [candidate][sd], fixed by the layout
  std::vector<int> by_fmin_;
  std::vector<double> frac_;
  std::vector<double> cost_;  // SplitForReward: each connected SD's D C / (D_max C_max)

  // ROUTE_LOOKAHEAD, fixed by the layout: per SD node c, its covered SDs nearest first
  // (cover_[cover_begin_[c] .. cover_begin_[c + 1]), with their rates) and the SD nodes one
  // slot's flight away, itself included, with the flight's cost.
  std::vector<int> cover_begin_, cover_sd_, reach_begin_, reach_sd_;
  std::vector<double> cover_rate_, reach_cost_;
  double power_max_speed_ = 0, hover_cost_ = 0;
  // ROUTE_LOOKAHEAD, per slot: node values, plan values G_k of the remaining steps, the cost of a
  // flight between the UAV and each SD node (+inf beyond d_max), p's connected SDs and rates,
  // the SDs served this slot, and SlotValue's scratch.
  std::vector<double> value_, plan_, plan_next_, p_dist_, p_cost_, p_rate_, need_;
  std::vector<int> p_sd_, bump_, need_order_;
};

}  // namespace uavmec::sim
