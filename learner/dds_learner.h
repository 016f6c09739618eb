// The learner process's DDS mode: the RunDriver (run_driver.h) fed by rollout workers and the
// expert generator over topics (docs/architecture.md). Every inbound sample is validated before
// use; a bad one is dropped, counted by cause, and logged once per (cause, sender).
#pragma once

#include "learner/options.h"
#include "learner/run_driver.h"

namespace uavmec::learner {

// Runs until run.episodes are learned (then tells workers to finish) or SIGINT/SIGTERM (then
// checkpoints and leaves the workers waiting for a resumed learner). Returns the exit code.
int RunDds(const LearnerOptions& options, const DriverHooks& hooks = {});

}  // namespace uavmec::learner
