#include "learner/inprocess.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <thread>

#include "config/config.h"
#include "process/process.h"
#include "rl/checkpoint_io.h"
#include "rl/metrics.h"
#include "rl/rollout.h"
#include "sim/world.h"

namespace uavmec::learner {

int RunInProcess(const LearnerOptions& o) {
  const config::RunConfig& cfg = o.config;
  const sim::SimParams params = config::ToSimParams(cfg);
  const sim::Layout layout = sim::Layout::Generate(params);
  const int replicas = cfg.run().replicas();
  const std::uint64_t seed = cfg.run().seed();
  const std::int64_t total = cfg.run().episodes();
  std::filesystem::create_directories(o.out_dir);
  const std::string ckpt_path = o.out_dir + "/latest.ckpt";

  rl::LearnerCore core(cfg, o.threads);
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
  std::vector<std::int64_t> actor_versions(params.num_uavs);
  for (int u = 0; u < params.num_uavs; ++u) {
    actors.emplace_back(params.ObsDim(), params.AllocDim(), cfg.network().hidden(),
                        cfg.network().layers(), rl::ActorKindOf(cfg.run().algorithm()));
    actors.back().ImportWeights(core.Weights(u));
    actor_versions[u] = core.version(u);
    recorders.emplace_back(u, replicas, params.slots, params.ObsDim(), params.AllocDim());
  }
  rl::MetricsWriter metrics(o.out_dir + "/metrics.csv", !o.resume_dir.empty(),
                            core.algorithm().MetricNames());
  const auto start = std::chrono::steady_clock::now();
  auto last_print = start;
  const std::int64_t start_episodes = core.episodes();
  const std::int64_t episodes_per_batch = static_cast<std::int64_t>(groups) * replicas;
  // Plays batch `batch` of every group with the weights in `actors` into `played`.
  std::uint64_t fragment = 0;
  auto play = [&](std::int64_t batch, std::vector<rl::Trajectory>* played) {
    for (int g = 0; g < groups; ++g) {
      const std::int64_t first = rl::BatchFirstEpisode(batch, groups, g, 0, replicas);
      world.Reset(seed, first);
      for (int u = 0; u < params.num_uavs; ++u) {
        recorders[u].Begin(g, first, actor_versions[u], fragment);
        sampling[u].Seed(rl::SamplingSeed(seed, first, u));
        actors[u].set_exploration(rl::ExplorationAt(cfg, actor_versions[u]));
      }
      rl::PlayRecorded(world, actors, sampling.data(), recorders.data());
      for (int u = 0; u < params.num_uavs; ++u) {
        played->push_back(std::move(recorders[u].trajectory()));
      }
    }
    ++fragment;
  };
  auto add = [&](std::vector<rl::Trajectory>* played) {
    for (auto& t : *played) core.AddTrajectory(std::move(t));
    played->clear();
  };
  auto write_round = [&](const std::vector<rl::UpdateStats>& stats) {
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
  };
  // The same schedule as sync workers over DDS: batch b with version max(0, b - sync_lag). With
  // lag 1 the next batch is played on a second thread while the update runs (the actors hold a
  // copy of the weights, so the two share nothing but the core's finished trajectories). After a
  // resume the first batch is played with the resumed version: older weights are not kept.
  const bool pipelined = cfg.run().sync() && cfg.run().sync_lag() > 0;
  std::int64_t next_batch = core.min_version();
  std::vector<rl::Trajectory> played, ahead;
  play(next_batch++, &played);
  add(&played);
  while (core.episodes() < total) {
    // SIGINT / SIGTERM end the run between rounds with the checkpoint of the last update, as the
    // DDS learner does; --resume continues from it.
    if (process::StopRequested()) {
      rl::WriteCheckpointFile(ckpt_path, core.ToCheckpoint());
      spdlog::info("stopped by signal at {} episodes, version {}; checkpoint {} written",
                   core.episodes(), core.min_version(), ckpt_path);
      return process::kExitOk;
    }
    // The rollout thread's failure is carried to this thread, and the thread is joined on every
    // path out of the update, so an exception ends the run with an error, not std::terminate.
    std::exception_ptr rollout_error;
    std::thread rollout;
    struct Joiner {
      std::thread& t;
      ~Joiner() {
        if (t.joinable()) t.join();
      }
    } joiner{rollout};
    if (pipelined && core.episodes() + episodes_per_batch < total) {
      rollout = std::thread([&, batch = next_batch++] {
        try {
          play(batch, &ahead);
        } catch (...) {
          rollout_error = std::current_exception();
        }
      });
    }
    const auto stats = core.UpdateReady();
    if (rollout.joinable()) rollout.join();
    if (rollout_error) std::rethrow_exception(rollout_error);
    for (int u = 0; u < params.num_uavs; ++u) {
      actors[u].ImportWeights(core.Weights(u));
      actor_versions[u] = core.version(u);
    }
    if (!stats.empty()) write_round(stats);
    if (!pipelined && core.episodes() < total) play(next_batch++, &ahead);
    add(&ahead);
  }
  if (!o.quiet)
    std::printf("checkpoint: %s\nmetrics: %s/metrics.csv\n", ckpt_path.c_str(), o.out_dir.c_str());
  return 0;
}

}  // namespace uavmec::learner
