#include "sim/heuristic_policies.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "sim/physics.h"

namespace uavmec::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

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
    : params_(params), num_sds_(sub.num_sds()) {
  const Channel channel(params);
  pair_dist_.resize(num_sds_ * num_sds_);
  pair_rate_.resize(num_sds_ * num_sds_);
  for (int c = 0; c < num_sds_; ++c) {
    for (int i = 0; i < num_sds_; ++i) {
      const Point& a = sub.sd_position(c);
      const Point& b = sub.sd_position(i);
      const double h = std::hypot(a[0] - b[0], a[1] - b[1]);
      pair_dist_[c * num_sds_ + i] = h;
      pair_rate_[c * num_sds_ + i] = channel.Rate(h);
    }
  }
  by_fmin_.resize(params.max_served);
  frac_.resize(params.AllocDim());
  cost_.resize(params.AllocDim());
}

void ExpertPolicy::Act(SubAreaBatch& sub, const float*, float* a1, float* a2) {
  const int alloc_dim = params_.AllocDim();
  const double f_max = params_.uav_cpu_hz;
  for (int r = 0; r < sub.replicas(); ++r) {
    // Target: the SD position that covers the most fairness-weighted feasible tasks.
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
    float* act = a1 + 2 * r;
    if (best < 0) {  // no SD in the sub-area: hover
      act[0] = -1.0f;
      act[1] = -1.0f;
    } else {
      const Point& p = sub.position(r);
      const Point& target = sub.sd_position(best);
      const double dx = target[0] - p[0], dy = target[1] - p[1];
      double theta = std::atan2(dy, dx);
      if (theta < 0) theta += 2.0 * kPi;
      const double d = std::min(std::hypot(dx, dy), params_.max_flight_m);
      act[0] = static_cast<float>(theta / kPi - 1.0);
      act[1] = static_cast<float>(2.0 * d / params_.max_flight_m - 1.0);
    }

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
