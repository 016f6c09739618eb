#include "learner/inprocess.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "config/config.h"
#include "rl/checkpoint_io.h"
#include "rl/metrics.h"
#include "rl/rollout.h"
#include "sim/world.h"

namespace uavmec::learner {

int RunInProcess(const InProcessOptions& o) {
  const config::RunConfig& cfg = o.config;
  const sim::SimParams params = config::ToSimParams(cfg);
  const sim::Layout layout = sim::Layout::Generate(params);
  const int replicas = cfg.run().replicas();
  const std::uint64_t seed = cfg.run().seed();
  const std::int64_t total = cfg.run().episodes();
  std::filesystem::create_directories(o.out_dir);
  const std::string ckpt_path = o.out_dir + "/latest.ckpt";

  rl::LearnerCore core(cfg, o.algo, o.threads);
  if (!o.resume_dir.empty()) {
    core.Restore(rl::ReadCheckpointFile(o.resume_dir + "/latest.ckpt"));
    if (!o.quiet) {
      std::printf("resumed at %lld episodes, version %lld\n",
                  static_cast<long long>(core.episodes()),
                  static_cast<long long>(core.min_version()));
    }
  }
  if (core.NeedsExpert()) {
    // The expert buffer, from episodes of their own seed (not the training tasks).
    const auto samples =
        rl::CollectExpertSamples(params, layout, replicas, HashSeed({seed, 0xe4e7u}), 0,
                                 cfg.gail().expert_buffer_episodes());
    for (const auto& s : samples) core.AddExpertSamples(s);
  }

  // One world stepped for each group in turn: the same work as G worker groups.
  const int groups = cfg.run().groups();
  sim::World world(params, layout, replicas);
  std::vector<rl::Actor> actors;
  std::vector<rl::TrajectoryRecorder> recorders;
  std::vector<Rng> sampling(params.num_uavs);
  for (int u = 0; u < params.num_uavs; ++u) {
    actors.emplace_back(params.ObsDim(), params.AllocDim(), cfg.network().hidden(),
                        cfg.network().layers());
    actors.back().ImportWeights(core.Weights(u));
    recorders.emplace_back(u, replicas, params.slots, params.ObsDim(), params.AllocDim());
  }
  rl::MetricsWriter metrics(o.out_dir + "/metrics.csv", !o.resume_dir.empty());
  const auto start = std::chrono::steady_clock::now();
  auto last_print = start;
  const std::int64_t start_episodes = core.episodes();
  std::uint64_t fragment = 0;
  while (core.episodes() < total) {
    const std::int64_t version = core.min_version();
    for (int g = 0; g < groups; ++g) {
      const std::int64_t first = rl::BatchFirstEpisode(version, groups, g, 0, replicas);
      world.Reset(seed, first);
      for (int u = 0; u < params.num_uavs; ++u) {
        recorders[u].Begin(g, first, core.version(u), fragment);
        sampling[u].Seed(rl::SamplingSeed(seed, first, u));
      }
      while (!world.Done()) {
        const int slot = world.sub(0).slot();
        world.Observe();
        for (int u = 0; u < params.num_uavs; ++u) {
          actors[u].Act(world.obs(u), replicas, &sampling[u], world.a1(u), world.a2(u),
                        recorders[u].logp_flight(slot), recorders[u].logp_alloc(slot));
          recorders[u].RecordActions(slot, world.obs(u), world.a1(u), world.a2(u));
        }
        world.Step();
        for (int u = 0; u < params.num_uavs; ++u) {
          recorders[u].RecordOutcome(slot, world.reward(u), world.terms(u));
        }
      }
      for (int u = 0; u < params.num_uavs; ++u) {
        recorders[u].Finish(world.sub(u));
        core.AddTrajectory(std::move(recorders[u].trajectory()));
      }
    }
    ++fragment;
    const auto stats = core.UpdateReady();
    if (stats.empty()) continue;
    for (int u = 0; u < params.num_uavs; ++u) actors[u].ImportWeights(core.Weights(u));

    const auto now = std::chrono::steady_clock::now();
    const rl::RoundMetrics m = rl::MakeRoundMetrics(
        core, stats, std::chrono::duration<double>(now - start).count(), start_episodes);
    metrics.Write(m);
    const bool done = core.episodes() >= total;
    if (core.updates() % cfg.run().checkpoint_every_updates() == 0 || done) {
      rl::WriteCheckpointFile(ckpt_path, core.ToCheckpoint());
    }
    if (!o.quiet && (done || now - last_print > std::chrono::seconds(2))) {
      std::printf("%s\n", rl::ProgressLine(m, total).c_str());
      std::fflush(stdout);
      last_print = now;
    }
  }
  if (!o.quiet)
    std::printf("checkpoint: %s\nmetrics: %s/metrics.csv\n", ckpt_path.c_str(), o.out_dir.c_str());
  return 0;
}

}  // namespace uavmec::learner
