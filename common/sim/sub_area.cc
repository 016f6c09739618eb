#include "sim/sub_area.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "sim/physics.h"

namespace uavmec::sim {

ObservationRange ObservationBounds(const SimParams& params) {
  ObservationRange r;
  r.lo.assign(params.ObsDim(), 0.0f);
  r.hi.assign(params.ObsDim(), 1.0f);
  // (cos, sin) of the direction to each shown SD, then to each shown UAV.
  const int sds = params.observed_sds, uavs = params.observed_uavs;
  for (int k = 0; k < sds; ++k) r.lo[3 + 7 * k] = r.lo[3 + 7 * k + 1] = -1.0f;
  for (int j = 0; j < uavs; ++j) r.lo[3 + 7 * sds + 3 * j] = r.lo[3 + 7 * sds + 3 * j + 1] = -1.0f;
  return r;
}
namespace {
constexpr double kSqrt2 = 1.41421356237309504880;

// std::hypot guards against overflow we cannot have at these scales, at several times the cost.
inline double Distance(double dx, double dy) { return std::sqrt(dx * dx + dy * dy); }

// Direction (cos, sin) of a horizontal offset; straight below counts as angle 0.
inline void Direction(double dx, double dy, double h, float* out) {
  if (h > 0.0) {
    out[0] = static_cast<float>(dx / h);
    out[1] = static_cast<float>(dy / h);
  } else {
    out[0] = 1.0f;
    out[1] = 0.0f;
  }
}
}  // namespace

SubAreaBatch::SubAreaBatch(const SimParams& params, const Layout& layout, int uav, int replicas)
    : params_(params),
      channel_(params),
      uav_(uav),
      replicas_(replicas),
      bounds_(SubAreaBounds(params, uav)),
      flight_bounds_(FlightBounds(params, uav)),
      sd_ids_(layout.sds_by_uav.at(uav)) {
  for (int id : sd_ids_) sd_pos_.push_back(layout.sds[id]);
  const int n = num_sds();
  ranked_ = std::min(n, std::max(params_.observed_sds, params_.max_served));
  p_max_speed_ = PropulsionPower(params_, params_.MaxSpeed());
  comp_norm_ = params_.kappa * params_.uav_cpu_hz * params_.uav_cpu_hz * params_.task_bits_max *
               params_.cycles_per_bit_max;
  u2u_norm_ = (params_.num_uavs - 1) * params_.area_m * kSqrt2;
  diag_ = std::hypot(params_.SubAreaWidth(), params_.SubAreaHeight());
  uav_dist_norm_ = params_.area_m * kSqrt2;

  rng_.resize(replicas_);
  pos_.resize(replicas_);
  bits_.resize(replicas_ * n);
  cpb_.resize(replicas_ * n);
  deadline_.resize(replicas_ * n);
  b_.resize(replicas_ * n);
  dist_.resize(replicas_ * n);
  order_.resize(replicas_ * n);
  rate_.resize(replicas_ * std::max(ranked_, 1));
  fmin_.resize(replicas_ * std::max(ranked_, 1));
  num_connected_.resize(replicas_);
  other_order_.resize(params_.num_uavs);
  other_dist_.resize(params_.num_uavs);
  records_.resize(replicas_);
  for (auto& rec : records_) {
    rec.alloc.resize(params_.AllocDim());
    rec.connected.resize(params_.max_served);
  }
  stats_.resize(replicas_);
}

void SubAreaBatch::DrawTasks(int r) {
  const int n = num_sds();
  Rng& rng = rng_[r];
  for (int i = 0; i < n; ++i) {
    bits_[r * n + i] = rng.Uniform(params_.task_bits_min, params_.task_bits_max);
    cpb_[r * n + i] = rng.Uniform(params_.cycles_per_bit_min, params_.cycles_per_bit_max);
    deadline_[r * n + i] = rng.Uniform(params_.deadline_s_min, params_.deadline_s_max);
  }
}

void SubAreaBatch::Reset(std::uint64_t run_seed, const std::int64_t* episode_ids) {
  slot_ = 0;
  prepared_ = false;
  const int n = num_sds();
  for (int r = 0; r < replicas_; ++r) {
    rng_[r].Seed(HashSeed({run_seed, static_cast<std::uint64_t>(episode_ids[r]),
                           static_cast<std::uint64_t>(uav_), 0x7a5cu}));
    if (params_.start == StartPosition::kUniform) {
      const double x = rng_[r].Uniform(bounds_.x0, bounds_.x1);
      const double y = rng_[r].Uniform(bounds_.y0, bounds_.y1);
      pos_[r] = {x, y};
    } else {
      pos_[r] = bounds_.Centre();
    }
    std::fill(b_.begin() + r * n, b_.begin() + (r + 1) * n, 0);
    stats_[r] = EpisodeStats{};
    DrawTasks(r);
  }
}

void SubAreaBatch::PrepareSlot() {
  if (prepared_) return;
  const int n = num_sds();
  const double radius = params_.coverage_radius_m;
  for (int r = 0; r < replicas_; ++r) {
    // data() + offset, not &v[offset]: a sub-area without SDs has empty buffers.
    double* dist = dist_.data() + static_cast<std::size_t>(r) * n;
    int* order = order_.data() + static_cast<std::size_t>(r) * n;
    for (int i = 0; i < n; ++i) {
      const double dx = sd_pos_[i][0] - pos_[r][0], dy = sd_pos_[i][1] - pos_[r][1];
      dist[i] = Distance(dx, dy);
      order[i] = i;
    }
    // Nearest first, ties to the lower index, so the connection order is well defined.
    std::partial_sort(order, order + ranked_, order + n, [dist](int a, int b) {
      return dist[a] < dist[b] || (dist[a] == dist[b] && a < b);
    });
    int connected = 0;
    for (int k = 0; k < ranked_; ++k) {
      const int i = order[k];
      const double rate = channel_.Rate(dist[i]);
      rate_[r * ranked_ + k] = rate;
      fmin_[r * ranked_ + k] =
          MinFeasibleFrequency(bits_[r * n + i], cpb_[r * n + i], deadline_[r * n + i], rate);
      if (k < params_.max_served && dist[i] <= radius) ++connected;
    }
    num_connected_[r] = connected;
  }
  prepared_ = true;
}

int SubAreaBatch::NumConnected(int r) {
  PrepareSlot();
  return num_connected_[r];
}
int SubAreaBatch::ConnectedLocal(int r, int k) {
  PrepareSlot();
  return order_[r * num_sds() + k];
}
double SubAreaBatch::ConnectedMinFrequency(int r, int k) {
  PrepareSlot();
  return fmin_[r * ranked_ + k];
}

void SubAreaBatch::Observe(const double* all_positions, float* obs) {
  PrepareSlot();
  const int n = num_sds(), dim = obs_dim(), big_k = params_.observed_sds;
  const int q = params_.observed_uavs, num_uavs = params_.num_uavs;
  const double lx = params_.SubAreaWidth(), ly = params_.SubAreaHeight();
  const float inv_slots = 1.0f / static_cast<float>(params_.slots);
  for (int r = 0; r < replicas_; ++r) {
    float* o = obs + static_cast<std::ptrdiff_t>(r) * dim;
    const Point& p = pos_[r];
    o[0] = static_cast<float>((p[0] - bounds_.x0) / lx);
    o[1] = static_cast<float>((p[1] - bounds_.y0) / ly);
    o[2] = static_cast<float>(slot_) * inv_slots;
    float* f = o + 3;
    const int shown = std::min(big_k, n);
    for (int k = 0; k < shown; ++k, f += 7) {
      const int i = order_[r * n + k];
      const double h = dist_[r * n + i];
      Direction(sd_pos_[i][0] - p[0], sd_pos_[i][1] - p[1], h, f);
      f[2] = static_cast<float>(h / diag_);
      f[3] = static_cast<float>(b_[r * n + i]) * inv_slots;
      f[4] = static_cast<float>(std::min(fmin_[r * ranked_ + k] / params_.uav_cpu_hz, 1.0));
      f[5] = k < num_connected_[r] ? 1.0f : 0.0f;
      f[6] = 1.0f;
    }
    std::fill(f, f + 7 * (big_k - shown), 0.0f);
    f += 7 * (big_k - shown);

    int others = 0;
    for (int u = 0; u < num_uavs; ++u) {
      if (u == uav_) continue;
      const double* op = all_positions + (static_cast<std::ptrdiff_t>(u) * replicas_ + r) * 2;
      other_dist_[u] = Distance(op[0] - p[0], op[1] - p[1]);
      other_order_[others++] = u;
    }
    const int shown_uavs = std::min(q, others);
    std::partial_sort(other_order_.begin(), other_order_.begin() + shown_uavs,
                      other_order_.begin() + others, [this](int a, int b) {
                        return other_dist_[a] < other_dist_[b] ||
                               (other_dist_[a] == other_dist_[b] && a < b);
                      });
    for (int k = 0; k < shown_uavs; ++k, f += 3) {
      const int u = other_order_[k];
      const double* op = all_positions + (static_cast<std::ptrdiff_t>(u) * replicas_ + r) * 2;
      Direction(op[0] - p[0], op[1] - p[1], other_dist_[u], f);
      f[2] = static_cast<float>(other_dist_[u] / uav_dist_norm_);
    }
    std::fill(f, f + 3 * (q - shown_uavs), 0.0f);
  }
}

void SubAreaBatch::Step(const float* a1, const float* a2) {
  PrepareSlot();
  const int n = num_sds(), alloc_dim = params_.AllocDim();
  const double f_max = params_.uav_cpu_hz, slots = params_.slots;
  for (int r = 0; r < replicas_; ++r) {
    SlotRecord& rec = records_[r];
    const float* act = a1 + 2 * r;
    const float* alloc = a2 + static_cast<std::ptrdiff_t>(alloc_dim) * r;
    rec.pos = pos_[r];
    rec.a1_raw = {act[0], act[1]};
    std::copy(alloc, alloc + alloc_dim, rec.alloc.begin());

    // Connect and serve (section 3, steps 2-4).
    double off = 0, res = 0, comp = 0;
    int served = 0;
    rec.num_connected = num_connected_[r];
    for (int k = 0; k < rec.num_connected; ++k) {
      const int i = order_[r * n + k];
      ConnectedSd& c = rec.connected[k];
      c.sd = sd_ids_[i];
      c.bits = bits_[r * n + i];
      c.cycles_per_bit = cpb_[r * n + i];
      c.deadline_s = deadline_[r * n + i];
      c.b_before = b_[r * n + i];
      c.f_hz = static_cast<double>(alloc[k]) * f_max;
      c.f_min_hz = fmin_[r * ranked_ + k];
      c.rate_bps = rate_[r * ranked_ + k];
      c.served = c.f_hz >= c.f_min_hz;
      if (c.served) {
        const double fairness = 1.0 - params_.fairness_lambda * c.b_before / slots;
        c.delay_s = c.bits / c.rate_bps + c.bits * c.cycles_per_bit / c.f_hz;
        c.e_comp_j = ComputeEnergy(params_, c.f_hz, c.bits, c.cycles_per_bit);
        b_[r * n + i] += 1;
        ++served;
        off += fairness * (c.rate_bps / params_.bandwidth_hz);
        res += c.f_hz;
        comp += c.e_comp_j;
        EpisodeStats& s = stats_[r];
        s.fairness_total += fairness;
        s.delay_total += c.delay_s;
        s.e_comp += c.e_comp_j;
      } else {
        c.delay_s = 0;
        c.e_comp_j = 0;
      }
    }
    stats_[r].offloads += served;
    stats_[r].violations += rec.num_connected - served;

    // Fly (step 5).
    const double u0 = std::clamp(static_cast<double>(act[0]), -1.0, 1.0);
    const double u1 = std::clamp(static_cast<double>(act[1]), -1.0, 1.0);
    rec.theta = kPi * (u0 + 1.0);
    rec.d_cmd = params_.max_flight_m * (u1 + 1.0) / 2.0;
    const Point& p = pos_[r];
    const Bounds& fly = flight_bounds_;
    const Point next = {std::clamp(p[0] + rec.d_cmd * std::cos(rec.theta), fly.x0, fly.x1),
                        std::clamp(p[1] + rec.d_cmd * std::sin(rec.theta), fly.y0, fly.y1)};
    rec.distance = Distance(next[0] - p[0], next[1] - p[1]);
    const double power = PropulsionPower(params_, rec.distance / params_.slot_s);
    rec.e_move = power * params_.slot_s;
    rec.next_pos = next;
    pos_[r] = next;
    stats_[r].e_move += rec.e_move;

    const int s_max = params_.max_served;
    rec.terms[kOff] = off / (s_max * params_.gamma_ref);
    rec.terms[kNum] = static_cast<double>(served) / s_max;
    rec.terms[kRes] = res / f_max;
    rec.terms[kMove] = power / p_max_speed_;  // P(v) tau / (P(v_max) tau)
    rec.terms[kComp] = comp / comp_norm_;
  }
  prepared_ = false;
}

void SubAreaBatch::FinishSlot(const double* all_next_positions, float* reward, float* terms) {
  const auto& w = params_.weights;
  for (int r = 0; r < replicas_; ++r) {
    SlotRecord& rec = records_[r];
    double spread = 0;
    for (int u = 0; u < params_.num_uavs; ++u) {
      if (u == uav_) continue;
      const double* op = all_next_positions + (static_cast<std::ptrdiff_t>(u) * replicas_ + r) * 2;
      spread += Distance(op[0] - pos_[r][0], op[1] - pos_[r][1]);
    }
    rec.terms[kU2u] = params_.num_uavs > 1 ? spread / u2u_norm_ : 0.0;
    // r_E = w1 r_Off + w2 r_Num + w3 r_Res - w4 r_Move - w5 r_Comp + w6 r_U2U (eq. 13)
    rec.reward = w[kOff] * rec.terms[kOff] + w[kNum] * rec.terms[kNum] + w[kRes] * rec.terms[kRes] -
                 w[kMove] * rec.terms[kMove] - w[kComp] * rec.terms[kComp] +
                 w[kU2u] * rec.terms[kU2u];
    stats_[r].extrinsic_return += rec.reward;
    if (reward) reward[r] = static_cast<float>(rec.reward);
    if (terms) {
      for (int j = 0; j < kNumRewardTerms; ++j) {
        terms[r * kNumRewardTerms + j] = static_cast<float>(rec.terms[j]);
      }
    }
  }
  ++slot_;
  if (!Done()) {
    for (int r = 0; r < replicas_; ++r) DrawTasks(r);
  }
  prepared_ = false;
}

}  // namespace uavmec::sim
