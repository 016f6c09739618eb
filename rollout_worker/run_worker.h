// Joining a run as a rollout worker over DDS: the run's RunInfo awaited and checked against this
// worker's config and place, the DDS links made, and the batch loop (worker.h) run over them.
#pragma once

#include <string>

#include "transport/run_member.h"

namespace uavmec::worker {

struct WorkerOptions {
  int uav = 0;
  int group = 0;
  // 0: the learner's E (RunInfo). Set, it is only checked against the learner's: a worker cannot
  // choose the batch shape of a run (the episode ids depend on it).
  int replicas = 0;
  transport::JoinOptions join;
  std::int64_t max_batches = 0;  // 0: until the learner says finished
  bool quiet = false;
};

// Runs the worker; returns the exit code (kExitOk when the learner finished, --max-batches were
// played or a signal arrived). Throws ExitError for the coded failures and std::exception for the
// others (kExitError).
int RunWorker(const WorkerOptions& options);

}  // namespace uavmec::worker
