// The command-line flags of every process that joins a run (the rollout worker and the expert
// generator), into a JoinOptions: one set of names, help texts and checks.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>

#include "transport/run_member.h"

namespace uavmec::transport {

inline void AddJoinOptions(CLI::App& app, JoinOptions* join) {
  app.add_option("--config", join->config_path,
                 "Run config (protobuf text format), as the learner's")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--run", join->run, "Run name (the DDS partition)")->required();
  app.add_option("--domain", join->domain, "DDS domain id")->capture_default_str();
  app.add_option_function<std::uint64_t>(
      "--seed", [join](const std::uint64_t& seed) { join->seed = seed; },
      "Run seed (overrides run.seed)");
  app.add_option("--learner-timeout", join->learner_timeout_s,
                 "Seconds to wait for the run's RunInfo at the start before exiting with 4 (once "
                 "joined, a quiet learner is waited for: see run.stall_timeout_s)")
      ->check(CLI::Range(0.001, 86400.0))
      ->capture_default_str();
}

}  // namespace uavmec::transport
