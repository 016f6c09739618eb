// uavmec_expert: runs the heuristic Expert on whole in-process worlds and publishes its
// (o, flight, alloc) samples per UAV to the learner until the learner's expert buffer is full.
// Exit codes as uavmec_worker's: 0 done, 2 error, 3 config mismatch, 4 no learner at the start,
// 5 stalled (run.stall_timeout_s), 7 a contested RunInfo. A learner that goes quiet is waited for,
// saying so.
#include "expert_generator/expert_generator.h"
#include "process/cli.h"
#include "transport/join_cli.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{"uavmec_expert: publishes the heuristic Expert's samples to the uavmec learner"};
  uavmec::expert::ExpertOptions o;
  uavmec::transport::AddJoinOptions(app, &o.join);
  app.add_option("--batch-episodes", o.batch_episodes,
                 "Episodes the Expert plays at once (default: the learner's run.replicas; the "
                 "samples are the same for any value)")
      ->check(CLI::Range(1, 64));
  app.add_option("--max-samples", o.max_samples,
                 "Stop after this many samples per UAV (0: when the learner is full)")
      ->check(CLI::Range(0, 1000000000))
      ->capture_default_str();
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);
  return uavmec::expert::RunExpertGenerator(o);
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_expert", argc, argv, Run);
}
