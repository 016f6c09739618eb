// The fixed part of a scenario: the sub-area grid and the SD positions (docs/model.md section 1).
#pragma once

#include <array>
#include <vector>

#include "sim/params.h"

namespace uavmec::sim {

using Point = std::array<double, 2>;

// Sub-area of one UAV: x in [x0, x1), y in [y0, y1) (the outer edge L belongs to the last cell).
struct Bounds {
  double x0, y0, x1, y1;
  Point Centre() const { return {0.5 * (x0 + x1), 0.5 * (y0 + y1)}; }
};

// UAV n owns cell (row = n / cols, col = n % cols).
Bounds SubAreaBounds(const SimParams& p, int uav);

// Where UAV n's flights may end: its cell, or the whole area with free_flight.
Bounds FlightBounds(const SimParams& p, int uav);

// The cell whose half-open interval contains the point.
int SubAreaOf(const SimParams& p, const Point& point);

struct Layout {
  std::vector<Point> sds;                    // every SD of the area, by global index
  std::vector<std::vector<int>> sds_by_uav;  // global SD indices in each sub-area, increasing

  // SDs uniform over the whole area, drawn from p.layout_seed.
  static Layout Generate(const SimParams& p);
};

}  // namespace uavmec::sim
