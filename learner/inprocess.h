// The in-process driver: worlds, the Expert (filling the expert buffer) and the learner core in
// one process, no transport. The same LearnerCore the DDS learner wraps.
#pragma once

#include <cstdint>
#include <string>

#include "config.pb.h"
#include "rl/learner_core.h"

namespace uavmec::learner {

struct InProcessOptions {
  config::RunConfig config;  // run.episodes, run.seed and run.replicas already applied
  rl::Algo algo = rl::Algo::kDppoil;
  std::string out_dir;     // metrics.csv and latest.ckpt go here
  std::string resume_dir;  // continue from resume_dir/latest.ckpt when set
  bool quiet = false;
  int threads = 2;
};

// Runs the whole training; returns the process exit code.
int RunInProcess(const InProcessOptions& options);

}  // namespace uavmec::learner
