// What both learner modes take from the command line: the in-process driver and the DDS learner
// run the same LearnerCore on the same config, so they share one options struct.
#pragma once

#include <string>

#include "config.pb.h"
#include "rl/learner_core.h"

namespace uavmec::learner {

struct LearnerOptions {
  config::RunConfig config;  // run.* overrides (the algorithm too) already applied
  std::string out_dir;       // metrics.csv and latest.ckpt go here
  std::string resume_dir;    // continue from resume_dir/latest.ckpt when set
  bool quiet = false;
  int threads = 2;  // for the per-UAV updates
  int domain = 0;   // DDS domain id (DDS mode only)
};

}  // namespace uavmec::learner
