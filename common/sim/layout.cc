#include "sim/layout.h"

#include <algorithm>

#include "base/rng.h"

namespace uavmec::sim {

Bounds SubAreaBounds(const SimParams& p, int uav) {
  const int row = uav / p.grid_cols, col = uav % p.grid_cols;
  const double w = p.SubAreaWidth(), h = p.SubAreaHeight();
  return {col * w, row * h, (col + 1) * w, (row + 1) * h};
}

Bounds FlightBounds(const SimParams& p, int uav) {
  return p.free_flight ? Bounds{0, 0, p.area_m, p.area_m} : SubAreaBounds(p, uav);
}

int SubAreaOf(const SimParams& p, const Point& point) {
  const int col = std::clamp(static_cast<int>(point[0] / p.SubAreaWidth()), 0, p.grid_cols - 1);
  const int row = std::clamp(static_cast<int>(point[1] / p.SubAreaHeight()), 0, p.grid_rows - 1);
  return row * p.grid_cols + col;
}

Layout Layout::Generate(const SimParams& p) {
  Layout layout;
  Rng rng(HashSeed({p.layout_seed, 0x1a70u}));
  layout.sds.resize(p.num_sds);
  layout.sds_by_uav.resize(p.num_uavs);
  for (int m = 0; m < p.num_sds; ++m) {
    const double x = rng.Uniform(0.0, p.area_m);
    const double y = rng.Uniform(0.0, p.area_m);
    layout.sds[m] = {x, y};
    layout.sds_by_uav[SubAreaOf(p, layout.sds[m])].push_back(m);
  }
  return layout;
}

}  // namespace uavmec::sim
