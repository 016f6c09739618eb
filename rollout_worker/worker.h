// The rollout worker (docs/architecture.md "Processes"): one UAV's sub-area stepped for E replicas,
// in lockstep with the other workers of its world over UavState, acting with the learner's latest
// weights and publishing one Trajectory per batch.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "transport/run_member.h"

namespace uavmec::worker {

struct WorkerOptions {
  int uav = 0;
  int group = 0;
  int replicas = 0;  // 0: the config's run.replicas
  std::string config_path;
  std::string run;
  int domain = 0;
  std::optional<std::uint64_t> seed;  // overrides run.seed
  std::int64_t max_batches = 0;       // 0: until the learner says finished
  double learner_timeout_s = 30;
  bool quiet = false;
};

// Runs the worker; returns the exit code (kExitOk when the learner finished, --max-batches were
// played or a signal arrived). Throws ExitError for the coded failures and std::exception for the
// others (kExitError).
int RunWorker(const WorkerOptions& options);

}  // namespace uavmec::worker
