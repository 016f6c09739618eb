// The in-process driver: worlds, the Expert (filling the expert buffer) and the learner core in
// one process, no transport. The same LearnerCore the DDS learner wraps.
#pragma once

#include "learner/options.h"

namespace uavmec::learner {

// Runs the whole training; returns the process exit code.
int RunInProcess(const LearnerOptions& options);

}  // namespace uavmec::learner
