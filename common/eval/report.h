// The evaluation report: per UAV and in total, mean, std and 95% confidence interval over
// episodes of every objective figure (docs/model.md section 4) and of the extrinsic return.
#pragma once

#include <string>
#include <vector>

#include "eval/evaluator.h"

namespace uavmec::eval {

struct Summary {
  double mean = 0, std = 0;        // std: sample standard deviation (n - 1)
  double ci_low = 0, ci_high = 0;  // mean -/+ t_{0.975, n-1} std / sqrt(n)
};

Summary Summarize(const std::vector<double>& values);

struct ReportMeta {
  std::string policy;
  std::string checkpoint;  // empty for heuristic policies
  std::uint64_t seed = 0;
  std::uint64_t config_hash = 0;
  // The streams that had two writers at once while the checkpoint was trained (its run's
  // learner_summary.json "contested"), comma-separated; "" when none or unknown.
  std::string contested;
};

// The metric names, in report order.
const std::vector<std::string>& MetricNames();
// Metric `name` of one UAV's (or a total's) episode.
double MetricValue(const sim::EpisodeStats& s, const std::string& name);

std::string ReportJson(const EvalResult& result, const ReportMeta& meta);
// A fixed-width table for stdout: one row per metric, mean +- CI half-width per UAV and total.
std::string ReportTable(const EvalResult& result, const ReportMeta& meta);

}  // namespace uavmec::eval
