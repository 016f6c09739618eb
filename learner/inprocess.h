// The in-process feed: worlds, the Expert (filling the expert buffer) and the learner core in one
// process, no transport, driven by the same RunDriver the DDS learner uses.
#pragma once

#include "learner/options.h"
#include "learner/run_driver.h"

namespace uavmec::learner {

// Runs the whole training; returns the process exit code.
int RunInProcess(const LearnerOptions& options, const DriverHooks& hooks = {});

}  // namespace uavmec::learner
