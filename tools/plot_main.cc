// uavmec_plot: learning curves (extrinsic return and offloads per world episode against
// episodes) from one or more metrics.csv files, as an SVG.
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "eval/csv.h"
#include "eval/plot.h"
#include "eval/stats.h"
#include "process/cli.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{"uavmec_plot: learning curves from metrics.csv files"};
  std::vector<std::string> inputs;
  std::string out = "learning_curve.svg", title = "Learning curves";
  int smooth = 10;
  app.add_option("--metrics", inputs, "metrics.csv files, each optionally FILE=LABEL")->required();
  app.add_option("--out", out, "SVG to write")->capture_default_str();
  app.add_option("--title", title, "Figure title")->capture_default_str();
  app.add_option("--smooth", smooth, "Moving-average window in updates")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);
  std::vector<uavmec::eval::Series> ret, off;
  for (const auto& input : inputs) {
    const auto eq = input.find('=');
    const std::string path = input.substr(0, eq);
    const std::string label = eq == std::string::npos ? path : input.substr(eq + 1);
    auto cols = uavmec::eval::ReadCsvColumns(path, {"episodes", "return", "offloads"});
    ret.push_back({label, cols["episodes"], uavmec::eval::TrailingMean(cols["return"], smooth)});
    off.push_back({label, cols["episodes"], uavmec::eval::TrailingMean(cols["offloads"], smooth)});
  }
  uavmec::eval::WriteLineChart(
      out, title, "episodes",
      {{"extrinsic return per episode", ret}, {"offloads per episode", off}});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_plot", argc, argv, Run);
}
