// uavmec_worker: the rollout worker of one UAV of one world (group), fed with weights by the
// learner over DDS. Exit codes: 0 done (learner finished, --max-batches, or a signal), 2 error,
// 3 config mismatch with the learner, 4 no learner at the start, 5 stalled (run.stall_timeout_s).
#include <CLI/CLI.hpp>
#include <cstdio>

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (app.count("--seed")) o.seed = seed;
  uavmec::transport::InstallStopHandlers();
  return uavmec::worker::RunWorker(o);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const uavmec::transport::Stopped&) {
    std::fprintf(stderr, "uavmec_worker: stopped by signal\n");
    return uavmec::transport::kExitOk;
  } catch (const uavmec::transport::ExitError& e) {
    std::fprintf(stderr, "uavmec_worker: %s\n", e.what());
    return e.code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uavmec_worker: error: %s\n", e.what());
    return uavmec::transport::kExitError;
  }
}
