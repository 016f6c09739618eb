// uavmec_learner: the learner. --inprocess runs worlds, the Expert and the learning core in one
// process; the default mode is fed over DDS by rollout workers and the expert generator.
#include <cstdio>
#include <iostream>

#include "config/config.h"
#include "learner/dds_learner.h"
#include "learner/inprocess.h"
#include "process/cli.h"
#include "rl/checkpoint_io.h"
#include "transport/run_member.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app{
      "uavmec_learner: the DPPOIL / PPO / MAPPO / DDPG / MADDPG learner for UAV-assisted MEC"};
  std::string algo, config_path, out_dir = "runs/latest", resume_dir;
  std::int64_t episodes = 0;
  std::uint64_t seed = 0;
  int replicas = 0, threads = 2, domain = 0, groups = 0, sync_lag = -1;
  std::string run_name;
  bool async = false;
  bool inprocess = false, print_config = false, quiet = false;
  app.add_flag("--inprocess", inprocess, "Run worlds, Expert and learner in this process (no DDS)");
  app.add_option("--algo", algo, "Algorithm (overrides run.algorithm, default dppoil)")
      ->check(CLI::IsMember(uavmec::rl::AlgorithmNames()));
  app.add_option("--config", config_path,
                 "Run config (protobuf text format); defaults to docs/model.md's");
  app.add_option("--episodes", episodes, "Training episodes (overrides run.episodes)")
      ->check(CLI::Range(1, 1000000000));
  app.add_option("--seed", seed, "Run seed (overrides run.seed)");
  app.add_option("--replicas", replicas, "Episodes per batch E (overrides run.replicas)")
      ->check(CLI::Range(1, 64));
  app.add_option("--groups", groups, "Worker groups (worlds) per update (overrides run.groups)")
      ->check(CLI::Range(1, 64));
  app.add_flag("--async", async, "Async mode: workers never wait for new weights (run.sync false)");
  app.add_option("--sync-lag", sync_lag,
                 "Sync mode: batch b plays with version b - L, so with 1 rollout overlaps the "
                 "update (overrides run.sync_lag)")
      ->check(CLI::Range(0, 1));
  app.add_option("--run", run_name, "Run name, the DDS partition (overrides run.name)");
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--out", out_dir, "Run folder: metrics.csv, latest.ckpt")->capture_default_str();
  app.add_option("--resume", resume_dir, "Continue from DIR/latest.ckpt (its config wins)");
  app.add_option("--threads", threads,
                 "Threads for the per-UAV updates (the result does not depend on it)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_flag("--print-config", print_config, "Print the effective config and exit");
  app.add_flag("--quiet", quiet, "No progress lines");
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);

  uavmec::config::RunConfig config;
  if (!resume_dir.empty()) {
    const auto ckpt = uavmec::rl::ReadCheckpointFile(resume_dir + "/latest.ckpt");
    // The checkpoint's algorithm, also for checkpoints written before run.algorithm existed.
    config = uavmec::rl::WithAlgorithm(ckpt.config(), ckpt.algo());
  } else if (!config_path.empty()) {
    config = uavmec::config::LoadConfigFile(config_path);
  } else {
    config = uavmec::config::DefaultConfig();
  }
  if (!algo.empty()) config = uavmec::rl::WithAlgorithm(config, algo);
  if (episodes > 0) config.mutable_run()->set_episodes(episodes);
  if (app.count("--seed")) config.mutable_run()->set_seed(seed);
  if (replicas > 0) config.mutable_run()->set_replicas(replicas);
  if (groups > 0) config.mutable_run()->set_groups(groups);
  if (async) config.mutable_run()->set_sync(false);
  if (sync_lag >= 0) config.mutable_run()->set_sync_lag(sync_lag);
  if (!run_name.empty()) config.mutable_run()->set_name(run_name);
  uavmec::config::ValidateConfig(config);
  if (print_config) {
    std::cout << uavmec::config::ConfigToText(config);
    return 0;
  }
  uavmec::learner::LearnerOptions o;
  o.config = config;
  o.out_dir = out_dir;
  o.resume_dir = resume_dir;
  o.quiet = quiet;
  o.threads = threads;
  o.domain = domain;
  if (!inprocess) return uavmec::learner::RunDds(o);
  return uavmec::learner::RunInProcess(o);
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_learner", argc, argv, Run);
}
