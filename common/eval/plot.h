// SVG figures: the trajectory plot of the paper's Fig. 3(c), and line charts for learning curves.
#pragma once

#include <string>
#include <vector>

#include "eval/evaluator.h"
#include "sim/layout.h"

namespace uavmec::eval {

// The sub-area grid, SDs as squares coloured by offloads per episode (with a legend), each UAV's
// episode-0 path in its own colour with its start (circle) and end (square) marked.
// Throws std::runtime_error naming the path if it cannot be written.
void WriteTrajectoryPlot(const std::string& path, const sim::SimParams& params,
                         const sim::Layout& layout, const EvalResult& result,
                         const std::string& title);

struct Series {
  std::string label;
  std::vector<double> x, y;
};

// Stacked panels, one per entry of `panels`, sharing the x axis.
void WriteLineChart(const std::string& path, const std::string& title, const std::string& x_label,
                    const std::vector<std::pair<std::string, std::vector<Series>>>& panels);

}  // namespace uavmec::eval
