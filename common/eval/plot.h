// SVG figures: the trajectory plot of the paper's Fig. 3(c), line charts for learning curves, and
// the comparison's figures (curves with confidence bands, grouped bars with intervals).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "eval/evaluator.h"
#include "sim/layout.h"

namespace uavmec::eval {

// What a trajectory plot draws: one episode, both its paths and its offloads, so that the SD
// colours say what the drawn flights achieved.
struct TrajectoryPlotData {
  std::vector<std::vector<sim::Point>> paths;  // [uav][p_0 .. p_T]
  std::vector<double> sd_offloads;             // per SD, in the same episode
  std::string episode = "episode 0";           // named in the legend
};

// The sub-area grid, SDs as squares coloured by their offloads in the episode (with a legend),
// each UAV's path in its own colour with its start (circle) and end (square) marked.
// Throws std::runtime_error naming the path if it cannot be written.
void WriteTrajectoryPlot(const std::string& path, const sim::SimParams& params,
                         const sim::Layout& layout, const TrajectoryPlotData& data,
                         const std::string& title);
// Episode 0 of an evaluation: its paths and its offloads.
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

// A fixed colour per method name (the same in every figure), else the palette's entry `index`.
std::string MethodColour(const std::string& method, int index);

// A mean curve with its confidence band (low <= mean <= high; NaN points are skipped).
struct Band {
  std::string label, colour;
  std::vector<double> x, mean, low, high;
};
struct ReferenceLine {
  std::string label, colour;
  double y = 0;
};
// One panel: each band as a line over a translucent area, each reference as a dashed horizontal
// line, a legend, and `note` (what the bands are) under the axis. The x axis runs from 0 to at
// least x_max.
void WriteBandChart(const std::string& path, const std::string& title, const std::string& x_label,
                    const std::string& y_label, const std::vector<Band>& bands,
                    const std::vector<ReferenceLine>& references, const std::string& note,
                    double x_max = 0);

struct Bar {
  std::string label, colour;
  double value = 0, low = 0, high = 0;  // error bar low..high; equal to value for none
  bool hatched = false;                 // drawn hatched: an interval of another kind (see note)
};
struct BarPanel {
  std::string title;
  std::vector<Bar> bars;
};
// Panels side by side, each with its own axis from 0, the bars of one method in the same colour
// in every panel, a legend and `note` at the bottom.
void WriteBarPanels(const std::string& path, const std::string& title,
                    const std::vector<BarPanel>& panels, const std::string& note);

}  // namespace uavmec::eval
