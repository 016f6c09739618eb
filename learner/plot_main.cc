// uavmec_plot: learning curves (extrinsic return and offloads per world episode against
// episodes) from one or more metrics.csv files, as an SVG.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "eval/plot.h"

namespace {

// Reads the named columns of a metrics CSV.
std::map<std::string, std::vector<double>> ReadColumns(const std::string& path,
                                                       const std::vector<std::string>& names) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + " is empty");
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');) header.push_back(h);
  std::map<std::string, int> index;
  for (const auto& n : names) {
    const auto it = std::find(header.begin(), header.end(), n);
    if (it == header.end()) throw std::runtime_error(path + " has no column '" + n + "'");
    index[n] = static_cast<int>(it - header.begin());
  }
  std::map<std::string, std::vector<double>> out;
  for (int row = 2; std::getline(in, line); ++row) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (cells.size() != header.size()) {
      throw std::runtime_error(path + ":" + std::to_string(row) + ": " +
                               std::to_string(cells.size()) + " cells, header has " +
                               std::to_string(header.size()));
    }
    for (const auto& [n, i] : index) out[n].push_back(std::stod(cells[i]));
  }
  return out;
}

// Trailing moving average over `window` rows.
std::vector<double> Smooth(const std::vector<double>& v, int window) {
  std::vector<double> out(v.size());
  double sum = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= static_cast<std::size_t>(window)) sum -= v[i - window];
    out[i] = sum / static_cast<double>(std::min<std::size_t>(i + 1, window));
  }
  return out;
}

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  std::vector<uavmec::eval::Series> ret, off;
  for (const auto& input : inputs) {
    const auto eq = input.find('=');
    const std::string path = input.substr(0, eq);
    const std::string label = eq == std::string::npos ? path : input.substr(eq + 1);
    auto cols = ReadColumns(path, {"episodes", "return", "offloads"});
    ret.push_back({label, cols["episodes"], Smooth(cols["return"], smooth)});
    off.push_back({label, cols["episodes"], Smooth(cols["offloads"], smooth)});
  }
  uavmec::eval::WriteLineChart(
      out, title, "episodes",
      {{"extrinsic return per episode", ret}, {"offloads per episode", off}});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uavmec_plot: error: %s\n", e.what());
    return 2;
  }
}
