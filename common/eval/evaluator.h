// Runs whole worlds in-process under a policy and gathers what the evaluation report, the trace
// and the trajectory plot need.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "config/config.h"
#include "sim/layout.h"
#include "sim/policy.h"
#include "sim/sub_area.h"

namespace uavmec::eval {

class TraceWriter;

// Makes the policy of one UAV; called once per sub-area batch.
using PolicyFactory = std::function<std::unique_ptr<sim::Policy>(const sim::SubAreaBatch&)>;

struct EvalOptions {
  std::uint64_t seed = 2026;  // task seed; episode e of every policy sees the same tasks
  std::int64_t episodes = 20;
  int replicas = 16;  // episodes stepped together; results do not depend on it
};

struct EvalResult {
  int num_uavs = 0;
  std::vector<std::vector<sim::EpisodeStats>> episodes;  // [episode][uav]
  std::vector<std::vector<sim::Point>> paths;            // episode 0: [uav][p_0 .. p_T]
  std::vector<double> sd_serves;                         // offloads per SD, summed over episodes
  std::vector<double> sd_serves_first;                   // offloads per SD in episode 0
};

// With a trace the episodes are stepped one at a time, so its lines come out in slot order.
EvalResult Evaluate(const config::RunConfig& config, const PolicyFactory& make_policy,
                    const EvalOptions& options, TraceWriter* trace = nullptr);

// Policies by name: "random" or "expert"; throws std::invalid_argument otherwise.
PolicyFactory HeuristicPolicyFactory(const std::string& name, const sim::SimParams& params);

}  // namespace uavmec::eval
