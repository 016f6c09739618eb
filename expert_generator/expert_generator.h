// The expert generator (docs/architecture.md "Processes"): runs the heuristic Expert on whole
// in-process worlds and publishes its (o, flight, alloc) samples per UAV to the learner until the
// learner's expert buffer is full. RunExpertGenerator joins the run over DDS; the generator's
// loop is the ExpertGenerator class in expert_generator.cc.
#pragma once

#include <cstdint>

#include "transport/run_member.h"

namespace uavmec::expert {

struct ExpertOptions {
  transport::JoinOptions join;
  // Episodes the Expert plays per call (a batch of worlds stepped together); 0: the learner's E.
  // The samples do not depend on it: it only groups the same episodes.
  int batch_episodes = 0;
  std::int64_t max_samples = 0;  // per uav; 0: until the learner is full
};

// Returns the exit code (kExitOk once the learner's buffer is full or --max-samples were sent).
// Throws ExitError for the coded failures (config mismatch, no learner, stalled).
int RunExpertGenerator(const ExpertOptions& options);

}  // namespace uavmec::expert
