// Small hand-made scenarios for the simulator tests.
#pragma once

#include <vector>

#include "sim/layout.h"
#include "sim/params.h"

namespace uavmec::sim::testing {

// One UAV over the whole 1000 m area, starting at its centre (500, 500).
inline SimParams OneUav() {
  SimParams p;
  p.num_uavs = 1;
  p.grid_rows = p.grid_cols = 1;
  p.observed_uavs = 0;
  return p;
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

}  // namespace uavmec::sim::testing
