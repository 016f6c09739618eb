// uavmec_worker: the rollout worker of one UAV of one world (group), fed with weights by the
// learner over DDS. Exit codes: 0 done (learner finished, --max-batches, or a signal), 2 error,
// 3 config mismatch with the learner, 4 no learner at the start, 5 stalled (run.stall_timeout_s),
// 7 a contested stream (run.on_contested STOP).
#include "process/cli.h"
#include "rollout_worker/run_worker.h"
#include "transport/join_cli.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{"uavmec_worker: rollout worker of one UAV for the uavmec learner"};
  uavmec::worker::WorkerOptions o;
  app.add_option("--uav", o.uav, "UAV index of this worker")
      ->required()
      ->check(CLI::Range(0, 1000000000));
  app.add_option("--group", o.group, "World (worker group) of this worker")
      ->required()
      ->check(CLI::Range(0, 1000000000));
  app.add_option("--replicas", o.replicas,
                 "Episodes per batch E: taken from the learner (RunInfo); if given, the worker "
                 "exits with 3 unless it is the learner's")
      ->check(CLI::Range(1, 64));
  uavmec::transport::AddJoinOptions(app, &o.join);
  app.add_option("--max-batches", o.max_batches,
                 "Exit after this many batches (0: until the learner says finished)")
      ->check(CLI::Range(0, 1000000000))
      ->capture_default_str();
  app.add_flag("--quiet", o.quiet, "No per-batch lines");
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);
  return uavmec::worker::RunWorker(o);
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_worker", argc, argv, Run);
}
