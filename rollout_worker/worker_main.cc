// uavmec_worker: the rollout worker of one UAV of one world (group), fed with weights by the
// learner over DDS. Exit codes: 0 done (learner finished, --max-batches, or a signal), 2 error,
// 3 config mismatch with the learner, 4 no learner at the start, 5 stalled (run.stall_timeout_s).
#include <cstdio>

#include "process/cli.h"
#include "rollout_worker/worker.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{"uavmec_worker: rollout worker of one UAV for the uavmec learner"};
  uavmec::worker::WorkerOptions o;
  std::uint64_t seed = 0;
  app.add_option("--uav", o.uav, "UAV index of this worker")
      ->required()
      ->check(CLI::Range(0, 1000000000));
  app.add_option("--group", o.group, "World (worker group) of this worker")
      ->required()
      ->check(CLI::Range(0, 1000000000));
  app.add_option("--replicas", o.replicas, "Episodes per batch E (overrides run.replicas)")
      ->check(CLI::Range(1, 64));
  app.add_option("--config", o.config_path, "Run config (protobuf text format), as the learner's")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--run", o.run, "Run name (the DDS partition)")->required();
  app.add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
  app.add_option("--seed", seed, "Run seed (overrides run.seed)");
  app.add_option("--max-batches", o.max_batches,
                 "Exit after this many batches (0: until the learner says finished)")
      ->check(CLI::Range(0, 1000000000))
      ->capture_default_str();
  app.add_option("--learner-timeout", o.learner_timeout_s,
                 "Seconds to wait for the run's RunInfo at the start before exiting with 4 (once "
                 "joined, a quiet learner is waited for: see run.stall_timeout_s)")
      ->check(CLI::Range(0.001, 86400.0))
      ->capture_default_str();
  app.add_flag("--quiet", o.quiet, "No per-batch lines");
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);
  if (app.count("--seed")) o.seed = seed;
  return uavmec::worker::RunWorker(o);
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_worker", argc, argv, Run);
}
