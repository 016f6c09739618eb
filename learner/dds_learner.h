// The learner process's DDS mode: the learning core fed by rollout workers and the expert
// generator over topics (DESIGN.md). Every inbound sample is validated before use; a bad one is
// dropped, counted by cause, and logged once per (cause, sender).
#pragma once

#include <string>

#include "config.pb.h"
#include "rl/learner_core.h"

namespace uavmec::learner {

struct DdsOptions {
  config::RunConfig config;  // run.* overrides already applied
  rl::Algo algo = rl::Algo::kDppoil;
  std::string out_dir;
  std::string resume_dir;  // continue from resume_dir/latest.ckpt when set
  int domain = 0;
  int threads = 2;
  bool quiet = false;
};

// Runs until run.episodes are learned (then tells workers to finish) or SIGINT/SIGTERM (then
// checkpoints and leaves the workers waiting for a resumed learner). Returns the exit code.
int RunDds(const DdsOptions& options);

}  // namespace uavmec::learner
