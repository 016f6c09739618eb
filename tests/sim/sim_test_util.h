// Small hand-made scenarios for the simulator tests.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/heuristic_policies.h"
#include "sim/layout.h"
#include "sim/params.h"
#include "sim/sub_area.h"

namespace uavmec::sim::testing {

// One UAV over the whole 1000 m area, starting at its centre (500, 500).
inline SimParams OneUav() {
  SimParams p;
  p.num_uavs = 1;
  p.grid_rows = p.grid_cols = 1;
  p.observed_uavs = 0;
  return p;
}

// A channel worked out by hand: H = 100 m, f_c = c / (4 pi) (K0 = 1), mu_LoS = mu_NLoS = 0 dB
// (the LoS bracket is 1), alpha = 3, P_t / sigma^2 = 0.255 / 1e-9: g = d^-3, so directly below the
// UAV g = 1e-6, SNR = 255, log2(1 + SNR) = 8 and R = W x 8 = 8 Mbit/s at W = 1 MHz.
inline void SetHandChannel(SimParams* p) {
  p->altitude_m = 100;
  p->carrier_hz = 3e8 / (4 * 3.14159265358979323846);
  p->light_speed_mps = 3e8;
  p->mu_los_db = p->mu_nlos_db = 0;
  p->path_loss_exponent = 3;
  p->sd_tx_power_w = 0.255;
  p->noise_w = 1e-9;
  p->bandwidth_hz = 1e6;
}

// Every task the same: D = 4 Mb, C = 1000 cycles/bit, tau_m = 2 s. Under the hand channel, directly
// below the UAV T_trans = 4e6 / 8e6 = 0.5 s and f_min = 4e9 / 1.5 = 8e9 / 3 Hz.
inline void SetFixedTasks(SimParams* p) {
  p->task_bits_min = p->task_bits_max = 4e6;
  p->cycles_per_bit_min = p->cycles_per_bit_max = 1000;
  p->deadline_s_min = p->deadline_s_max = 2;
}

inline Layout MakeLayout(const SimParams& p, const std::vector<Point>& sds) {
  Layout layout;
  layout.sds = sds;
  layout.sds_by_uav.resize(p.num_uavs);
  for (int m = 0; m < static_cast<int>(sds.size()); ++m) {
    layout.sds_by_uav[SubAreaOf(p, sds[m])].push_back(m);
  }
  return layout;
}

// An allocation of everything to slot `k` (S = idle).
inline std::vector<float> AllTo(const SimParams& p, int k) {
  std::vector<float> a(p.AllocDim(), 0.0f);
  a[k] = 1.0f;
  return a;
}

// The Expert's actions in the first slot of episode 0 of one replica over `sds`.
struct ExpertAction {
  std::vector<float> a1, a2;
};
inline ExpertAction FirstExpertAction(const SimParams& p, const std::vector<Point>& sds) {
  const Layout layout = MakeLayout(p, sds);
  SubAreaBatch sub(p, layout, 0, 1);
  const std::int64_t episode0 = 0;
  sub.Reset(1, &episode0);
  ExpertPolicy expert(p, sub);
  ExpertAction out{std::vector<float>(2), std::vector<float>(p.AllocDim())};
  std::vector<float> obs(p.ObsDim());
  sub.Observe(nullptr, obs.data());
  expert.Act(sub, obs.data(), out.a1.data(), out.a2.data());
  return out;
}

}  // namespace uavmec::sim::testing
