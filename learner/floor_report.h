// How close a training run came to its arithmetic floor, reported by every run in
// learner_summary.json ("floor") and on its last progress line (docs/throughput.md, "The floor
// fraction of a run"). The floor is the run's update FLOP (rl/flop_model.h, with the epochs and
// gradient steps each round actually ran) over the 64-wide GEMM rate (nn/gemm_rate.h) times the
// learner's threads; the fractions are that floor over the time the updates took and over the
// training wall time. A resumed run counts this session only, as metrics.csv's wall_s does.
//
// The rate is measured when the run starts (0.2 s on the learner's thread), not read from a
// cache: the ratio is only stable against a rate taken under the run's own conditions (the
// guests of this project change CPUs and neighbours from one week to the next under the same
// model name), and 0.2 s is noise beside any run long enough for its fraction to mean anything.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "config.pb.h"
#include "eval/json.h"
#include "rl/algorithm.h"

namespace uavmec::learner {

class FloorReport {
 public:
  static constexpr double kMeasureSeconds = 0.2;

  // Measures the GEMM rate now, on the calling thread.
  FloorReport(const config::RunConfig& config, int threads);
  // Figures known beforehand (the tests' hand counts).
  FloorReport(const config::RunConfig& config, int threads, double gemm_gflops);

  // One update round: its agents' stats, the seconds the update took, the training wall time so
  // far (metrics.csv's wall_s of the round); the process's CPU time so far is read here.
  void AddRound(const std::vector<rl::UpdateStats>& stats, double update_s, double wall_s);

  double flop() const { return flop_; }
  double gemm_gflops() const { return gemm_gflops_; }
  // flop / (rate x threads), in seconds.
  double floor_s() const;
  // floor_s over the updates' time and over the training wall time (NaN before the first round).
  double update_fraction() const;
  double wall_fraction() const;
  // flop / rate, one core's floor, over the process's CPU time during training: the figure
  // uavmec_bench_learner's floor_fraction compares with (it divides by CPU time too), and the one
  // a machine shared with other work does not move much; wall_fraction falls with the sharing.
  double cpu_fraction() const;

  // "floor": {...} into the summary's object.
  void AddToSummary(eval::Json* json) const;
  // "  floor 0.61 update / 0.48 wall / 0.55 CPU (8.99 TFLOP, 140.2 GFLOP/s x 2)"
  std::string ProgressText() const;

 private:
  const config::RunConfig config_;
  const rl::AgentLayout layout_;
  const int threads_;
  double gemm_gflops_ = 0;
  std::string measured_at_;  // UTC, ISO 8601
  double cpu_start_s_ = 0;   // the process's CPU time when training started
  double flop_ = 0, update_s_ = 0, wall_s_ = 0, cpu_s_ = 0;
  std::int64_t rounds_ = 0;
};

}  // namespace uavmec::learner
