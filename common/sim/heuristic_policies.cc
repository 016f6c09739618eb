#include "sim/heuristic_policies.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "sim/physics.h"

namespace uavmec::sim {

RandomPolicy::RandomPolicy(const SimParams& params, int uav, int replicas)
    : uav_(uav), alloc_dim_(params.AllocDim()), rng_(replicas) {}

void RandomPolicy::BeginEpisodes(std::uint64_t run_seed, const std::int64_t* episode_ids) {
  for (std::size_t r = 0; r < rng_.size(); ++r) {
    rng_[r].Seed(HashSeed({run_seed, static_cast<std::uint64_t>(episode_ids[r]),
                           static_cast<std::uint64_t>(uav_), 0x2a4dau}));
  }
}

void RandomPolicy::Act(SubAreaBatch& sub, const float*, float* a1, float* a2) {
  for (int r = 0; r < sub.replicas(); ++r) {
    Rng& rng = rng_[r];
    a1[2 * r] = static_cast<float>(rng.Uniform(-1.0, 1.0));
    a1[2 * r + 1] = static_cast<float>(rng.Uniform(-1.0, 1.0));
    // Dirichlet(1) as normalised Exponential(1) variates.
    float* a = a2 + alloc_dim_ * r;
    double total = 0;
    for (int j = 0; j < alloc_dim_; ++j) {
      const double e = -std::log1p(-rng.Uniform());
      a[j] = static_cast<float>(e);
      total += e;
    }
    for (int j = 0; j < alloc_dim_; ++j) a[j] = static_cast<float>(a[j] / total);
  }
}

ExpertPolicy::ExpertPolicy(const SimParams& params, const SubAreaBatch& sub)
    : params_(params), channel_(params), num_sds_(sub.num_sds()) {
  const int n = num_sds_;
  pair_dist_.resize(n * n);
  pair_rate_.resize(n * n);
  for (int c = 0; c < n; ++c) {
    for (int i = 0; i < n; ++i) {
      const Point& a = sub.sd_position(c);
      const Point& b = sub.sd_position(i);
      const double h = std::hypot(a[0] - b[0], a[1] - b[1]);
      pair_dist_[c * n + i] = h;
      pair_rate_[c * n + i] = channel_.Rate(h);
    }
  }
  by_fmin_.resize(params.max_served);
  frac_.resize(params.AllocDim());
  cost_.resize(params.AllocDim());
  if (params.expert_route != ExpertRoute::kLookahead) return;

  power_max_speed_ = PropulsionPower(params, params.MaxSpeed());
  // The covered set as SubAreaBatch connects it: h <= R, nearest first, ties to the lower index.
  std::vector<int> order(n);
  cover_begin_.push_back(0);
  reach_begin_.push_back(0);
  for (int c = 0; c < n; ++c) {
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int i, int j) { return pair_dist_[c * n + i] < pair_dist_[c * n + j]; });
    for (int i : order) {
      const double h = pair_dist_[c * n + i];
      if (h <= params.coverage_radius_m) {
        cover_sd_.push_back(i);
        cover_rate_.push_back(pair_rate_[c * n + i]);
      }
      if (h <= params.max_flight_m) {
        reach_sd_.push_back(i);
        reach_cost_.push_back(MoveCost(h));
      }
    }
    cover_begin_.push_back(static_cast<int>(cover_sd_.size()));
    reach_begin_.push_back(static_cast<int>(reach_sd_.size()));
  }
  hover_cost_ = MoveCost(0);
  value_.resize(n + 1);
  plan_.resize(n + 1);
  plan_next_.resize(n + 1);
  p_dist_.resize(n);
  p_cost_.resize(n);
  p_rate_.resize(params.max_served);
  p_sd_.resize(params.max_served);
  need_.resize(params.max_served);
  need_order_.resize(params.max_served);
  bump_.resize(n);
}

double ExpertPolicy::MoveCost(double distance_m) const {
  return params_.weights[kMove] * PropulsionPower(params_, distance_m / params_.slot_s) /
         power_max_speed_;
}

int ExpertPolicy::GreedyTarget(SubAreaBatch& sub, int r) const {
  const double f_max = params_.uav_cpu_hz;
  int best = -1;
  double best_score = -1.0;
  for (int c = 0; c < num_sds_; ++c) {
    double score = 0;
    for (int i = 0; i < num_sds_; ++i) {
      if (pair_dist_[c * num_sds_ + i] > params_.coverage_radius_m) continue;
      const double f_min =
          MinFeasibleFrequency(sub.task_bits(r, i), sub.task_cycles_per_bit(r, i),
                               sub.task_deadline(r, i), pair_rate_[c * num_sds_ + i]);
      if (f_min <= f_max) {
        score += 1.0 - params_.fairness_lambda * sub.offloads(r, i) / params_.slots;
      }
    }
    if (score > best_score) {
      best_score = score;
      best = c;
    }
  }
  return best;
}

namespace {
// No flight, in the learner's encoding (heading and distance at their lowest).
void Hover(float* act) {
  act[0] = -1.0f;
  act[1] = -1.0f;
}
}  // namespace

void ExpertPolicy::FlyGreedy(SubAreaBatch& sub, int r, float* act) const {
  const int target = GreedyTarget(sub, r);
  if (target < 0) {
    Hover(act);
  } else {
    FlyTowards(sub.position(r), sub.sd_position(target), act);
  }
}

void ExpertPolicy::FlyTowards(const Point& from, const Point& to, float* act) const {
  const double dx = to[0] - from[0], dy = to[1] - from[1];
  double theta = std::atan2(dy, dx);
  if (theta < 0) theta += 2.0 * kPi;
  const double d = std::min(std::hypot(dx, dy), params_.max_flight_m);
  act[0] = static_cast<float>(theta / kPi - 1.0);
  act[1] = static_cast<float>(2.0 * d / params_.max_flight_m - 1.0);
}

double ExpertPolicy::SlotValue(const SubAreaBatch& sub, int r, const int* sds, const double* rates,
                               int count) {
  const int s_max = params_.max_served;
  const int connected = std::min(count, s_max);
  const double f_max = params_.uav_cpu_hz;
  for (int k = 0; k < connected; ++k) {
    const int i = sds[k];
    need_[k] = MinFeasibleFrequency(sub.task_bits(r, i), sub.task_cycles_per_bit(r, i),
                                    sub.task_deadline(r, i), rates[k]) /
               f_max / (1.0 - kSmoothing);
    int j = k;  // insertion: stable, as the allocation's sort
    for (; j > 0 && need_[need_order_[j - 1]] > need_[k]; --j) need_order_[j] = need_order_[j - 1];
    need_order_[j] = k;
  }
  double remaining = 1.0, off = 0;
  int served = 0;
  for (int j = 0; j < connected; ++j) {
    const int k = need_order_[j];
    if (!std::isfinite(need_[k]) || need_[k] > remaining) continue;
    remaining -= need_[k];
    const int i = sds[k];
    const double fairness =
        1.0 - params_.fairness_lambda * (sub.offloads(r, i) + bump_[i]) / params_.slots;
    off += fairness * rates[k] / params_.bandwidth_hz;
    ++served;
  }
  // r_Res: both allocations hand the served SDs their f_min and more; counting the whole of f_max
  // keeps a waypoint that serves someone worth w_res over one that serves nobody. r_Comp (at
  // most a few units) and r_U2U (at most w_u2u) are left out: the allocation and the other UAVs
  // set them, not the waypoint.
  const auto& w = params_.weights;
  return w[kOff] * off / (s_max * params_.gamma_ref) + w[kNum] * served / s_max +
         (served > 0 ? w[kRes] : 0.0);
}

void ExpertPolicy::FlyLookahead(SubAreaBatch& sub, int r, float* act) {
  const int n = num_sds_;
  const Point& p = sub.position(r);
  constexpr double kUnreachable = std::numeric_limits<double>::infinity();
  int reachable = 0;
  for (int j = 0; j < n; ++j) {
    const Point& q = sub.sd_position(j);
    p_dist_[j] = std::hypot(q[0] - p[0], q[1] - p[1]);
    p_cost_[j] = p_dist_[j] <= params_.max_flight_m ? MoveCost(p_dist_[j]) : kUnreachable;
    reachable += p_dist_[j] <= params_.max_flight_m;
  }
  if (reachable == 0) {
    // No waypoint within one slot (a cell without SDs near the start): the plan would only ever
    // hover, so head for the greedy target instead.
    FlyGreedy(sub, r, act);
    return;
  }
  for (int c = 0; c < n; ++c) {
    const int b = cover_begin_[c];
    value_[c] = SlotValue(sub, r, &cover_sd_[b], &cover_rate_[b], cover_begin_[c + 1] - b);
  }
  const int connected = sub.NumConnected(r);
  for (int k = 0; k < connected; ++k) {
    p_sd_[k] = sub.ConnectedLocal(r, k);
    p_rate_[k] = channel_.Rate(p_dist_[p_sd_[k]]);
  }
  value_[n] = SlotValue(sub, r, p_sd_.data(), p_rate_.data(), connected);

  // The flight of slot t lands where slot t + 1 is served: T - 1 - t services are still to come.
  const int horizon = std::min(params_.expert_lookahead_slots, params_.slots - 1 - sub.slot());
  // plan_[a]: the best sum, over the steps after the first, of V(next waypoint) - its flight's
  // cost, from waypoint a (G_0 = 0).
  std::fill(plan_.begin(), plan_.end(), 0.0);
  for (int step = 1; step < horizon; ++step) {
    for (int a = 0; a < n; ++a) {
      double best = p_cost_[a] < kUnreachable ? value_[n] - p_cost_[a] + plan_[n] : -kUnreachable;
      for (int e = reach_begin_[a]; e < reach_begin_[a + 1]; ++e) {
        const int b = reach_sd_[e];
        best = std::max(best, value_[b] - reach_cost_[e] + plan_[b]);
      }
      plan_next_[a] = best;
    }
    double best = value_[n] - hover_cost_ + plan_[n];
    for (int j = 0; j < n; ++j) {
      if (p_cost_[j] < kUnreachable) best = std::max(best, value_[j] - p_cost_[j] + plan_[j]);
    }
    plan_next_[n] = best;
    plan_.swap(plan_next_);
  }
  // The first flight; in the last slot (horizon 0) only its cost counts. Ties go to hovering,
  // then to the lowest SD index.
  auto gain = [&](int b) { return horizon > 0 ? value_[b] + plan_[b] : 0.0; };
  int target = n;
  double best = gain(n) - hover_cost_;
  for (int j = 0; j < n; ++j) {
    if (p_cost_[j] == kUnreachable) continue;
    const double score = gain(j) - p_cost_[j];
    if (score > best) {
      best = score;
      target = j;
    }
  }
  if (target == n) {
    Hover(act);
  } else {
    FlyTowards(p, sub.sd_position(target), act);
  }
}

void ExpertPolicy::Act(SubAreaBatch& sub, const float*, float* a1, float* a2) {
  const int alloc_dim = params_.AllocDim();
  const double f_max = params_.uav_cpu_hz;
  const bool lookahead = params_.expert_route == ExpertRoute::kLookahead;
  for (int r = 0; r < sub.replicas(); ++r) {
    // Allocation: the cheapest deadlines first, then the remainder in proportion to f_min.
    const int connected = sub.NumConnected(r);
    std::iota(by_fmin_.begin(), by_fmin_.begin() + connected, 0);
    // Insertion sort: stable, S is small, and std::stable_sort would allocate every slot.
    for (int j = 1; j < connected; ++j) {
      const int k = by_fmin_[j];
      int i = j;
      for (;
           i > 0 && sub.ConnectedMinFrequency(r, by_fmin_[i - 1]) > sub.ConnectedMinFrequency(r, k);
           --i) {
        by_fmin_[i] = by_fmin_[i - 1];
      }
      by_fmin_[i] = k;
    }
    std::fill(frac_.begin(), frac_.end(), 0.0);
    double remaining = 1.0, allocated_fmin = 0.0;
    for (int j = 0; j < connected; ++j) {
      const int k = by_fmin_[j];
      const double f_min = sub.ConnectedMinFrequency(r, k);
      const double need = f_min / f_max / (1.0 - kSmoothing);
      if (!std::isfinite(need) || need > remaining) continue;
      frac_[k] = need;
      remaining -= need;
      allocated_fmin += f_min;
    }
    if (allocated_fmin > 0 && params_.expert_allocation == ExpertAllocation::kRewardOptimal) {
      SplitForReward(sub, r, connected, remaining);
    } else if (allocated_fmin > 0) {
      for (int k = 0; k < connected; ++k) {
        if (frac_[k] > 0) frac_[k] += remaining * sub.ConnectedMinFrequency(r, k) / allocated_fmin;
      }
    } else {
      frac_[alloc_dim - 1] = 1.0;
    }
    float* a = a2 + alloc_dim * r;
    for (int j = 0; j < alloc_dim; ++j) {
      a[j] = static_cast<float>((1.0 - kSmoothing) * frac_[j] + kSmoothing / alloc_dim);
    }

    float* act = a1 + 2 * r;
    if (lookahead) {
      // The next slot's fairness counts this slot's service: staying over the same SDs is worth
      // less by 1/T each.
      std::fill(bump_.begin(), bump_.end(), 0);
      for (int k = 0; k < connected; ++k) {
        if (frac_[k] > 0) bump_[sub.ConnectedLocal(r, k)] = 1;
      }
      FlyLookahead(sub, r, act);
      continue;
    }
    FlyGreedy(sub, r, act);
  }
}

void ExpertPolicy::SplitForReward(SubAreaBatch& sub, int r, int connected, double remaining) {
  // Maximise sum_i w_res x_i - w_comp c_i x_i^2 over the served SDs (frac_ > 0) with x_i >= its
  // minimum m_i and sum x_i <= sum m_i + remaining. KKT: x_i = max(m_i, (w_res - lambda) /
  // (2 w_comp c_i)), with lambda >= 0 the smallest price whose shares fit; what is left goes
  // to idle (a negative marginal gain: more f costs more energy than it earns).
  const double w_res = params_.weights[kRes], w_comp = params_.weights[kComp];
  const double dc_max = params_.task_bits_max * params_.cycles_per_bit_max;
  const int idle = params_.AllocDim() - 1;
  double budget = remaining;
  for (int k = 0; k < connected; ++k) {
    budget += frac_[k];
    const int local = sub.ConnectedLocal(r, k);
    cost_[k] = sub.task_bits(r, local) * sub.task_cycles_per_bit(r, local) / dc_max;
  }
  auto share = [&](int k, double lambda) {
    const double c = cost_[k];
    const double best = w_comp > 0 && c > 0 ? (w_res - lambda) / (2.0 * w_comp * c)
                                            : std::numeric_limits<double>::infinity();
    return std::max(frac_[k], best);
  };
  auto total = [&](double lambda) {
    double sum = 0;
    for (int k = 0; k < connected; ++k) {
      if (frac_[k] > 0) sum += share(k, lambda);
    }
    return sum;
  };
  double lambda = 0;
  if (total(0) > budget) {
    // total() falls with lambda and equals sum m_i <= budget at lambda = w_res.
    double lo = 0, hi = std::max(w_res, 0.0);
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (total(mid) > budget ? lo : hi) = mid;
    }
    lambda = hi;
  }
  double used = 0;
  for (int k = 0; k < connected; ++k) {
    if (frac_[k] > 0) frac_[k] = share(k, lambda);
    used += frac_[k];
  }
  frac_[idle] += std::max(0.0, budget - used);
}

}  // namespace uavmec::sim
