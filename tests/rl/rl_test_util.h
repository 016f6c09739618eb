// Small configs and deterministic rollouts for the learner-core tests.
#pragma once

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <stdexcept>
#include <vector>

#include "config/config.h"
#include "nn/normalizer.h"
#include "rl/expert_buffer.h"
#include "rl/learner_core.h"
#include "rl/rollout.h"
#include "sim/world.h"

namespace uavmec::rl::testing {

// The paper scenario with few replicas and slots, so an update takes milliseconds; `extra`
// (text format) is merged over it.
inline config::RunConfig SmallConfig(const std::string& extra = "") {
  config::RunConfig c =
      config::ParseConfig("scenario { slots: 6 } run { replicas: 2 episodes: 40 }");
  if (!google::protobuf::TextFormat::MergeFromString(extra, &c)) {
    throw std::invalid_argument("bad test config: " + extra);
  }
  config::ValidateConfig(c);
  return c;
}

// Batch `batch` of world `group` for every UAV (the episodes BatchFirstEpisode numbers), acted by
// the core's current weights with sampling seeded by the first episode, so the same call gives
// the same trajectories. Sync mode consumes batch b at version b.
inline std::vector<Trajectory> Rollout(const LearnerCore& core, std::int64_t batch, int group = 0) {
  const config::RunConfig& cfg = core.config();
  const sim::SimParams p = config::ToSimParams(cfg);
  const sim::Layout layout = sim::Layout::Generate(p);
  const int reps = cfg.run().replicas();
  const std::int64_t first_episode = BatchFirstEpisode(batch, cfg.run().groups(), group, 0, reps);
  sim::World world(p, layout, reps);
  world.Reset(cfg.run().seed(), first_episode);
  std::vector<std::unique_ptr<Actor>> actors;
  std::vector<TrajectoryRecorder> rec;
  std::vector<Rng> rng;
  for (int u = 0; u < p.num_uavs; ++u) {
    actors.push_back(core.NewActor(u));
    actors.back()->set_exploration(ExplorationAt(cfg, core.version(u)));
    rec.emplace_back(u, reps, p.slots, p.ObsDim(), p.AllocDim());
    rec.back().Begin(group, first_episode, core.version(u),
                     static_cast<std::uint64_t>(first_episode));
    rng.emplace_back(static_cast<std::uint64_t>(first_episode * 31 + u));
  }
  PlayRecorded(world, actors, rng.data(), rec.data());
  std::vector<Trajectory> out;
  for (int u = 0; u < p.num_uavs; ++u) out.push_back(rec[u].trajectory());
  return out;
}

inline void FillExpert(LearnerCore& core) {
  const sim::SimParams p = config::ToSimParams(core.config());
  for (const auto& s : CollectExpertSamples(p, sim::Layout::Generate(p), 4, 99, 0,
                                            core.config().gail().expert_buffer_episodes())) {
    core.AddExpertSamples(s);
  }
}

// One full round: roll out batch `batch`, feed, update.
inline std::vector<UpdateStats> Round(LearnerCore& core, std::int64_t batch) {
  for (auto& t : Rollout(core, batch)) core.AddTrajectory(std::move(t));
  return core.UpdateReady();
}

// n expert pairs on the observations `obs`, flying (0.5, 0.5) with the uniform allocation.
inline void AddExpertPairs(const Eigen::MatrixXf& obs, int alloc_dim, ExpertBuffer* expert) {
  const int n = static_cast<int>(obs.cols());
  ExpertSamples s;
  s.obs_dim = static_cast<int>(obs.rows());
  s.alloc_dim = alloc_dim;
  s.count = n;
  s.obs.assign(obs.data(), obs.data() + obs.size());
  s.flight.assign(n * kFlightDim, 0.5f);
  s.alloc.assign(n * alloc_dim, 1.0f / alloc_dim);
  ASSERT_EQ(expert->Add(s), 0);
}

// A discriminator's batch of n agent pairs: uniform observations in [lo, hi] (seed 3), every
// flight component `flight_value`, the uniform allocation; as many expert pairs on the same
// observations (AddExpertPairs) and the policy's normaliser fitted to them (obs_n: the
// observations through it).
struct DiscriminatorData {
  DiscriminatorData(const config::RunConfig& cfg, int n, float flight_value, double lo = -1,
                    double hi = 1)
      : obs_dim(config::ToSimParams(cfg).ObsDim()),
        alloc_dim(config::ToSimParams(cfg).AllocDim()),
        obs(obs_dim, n),
        flight(Eigen::MatrixXf::Constant(kFlightDim, n, flight_value)),
        alloc(Eigen::MatrixXf::Constant(alloc_dim, n, 1.0f / alloc_dim)),
        expert(obs_dim, alloc_dim, n),
        norm(obs_dim) {
    Rng data(3);
    for (int i = 0; i < n; ++i) {
      for (int d = 0; d < obs_dim; ++d) obs(d, i) = static_cast<float>(data.Uniform(lo, hi));
    }
    norm.Update(obs);
    norm.Normalize(obs, &obs_n);
    AddExpertPairs(obs);
  }
  void AddExpertPairs(const Eigen::MatrixXf& expert_obs) {
    testing::AddExpertPairs(expert_obs, alloc_dim, &expert);
  }
  int obs_dim, alloc_dim;
  Eigen::MatrixXf obs, obs_n, flight, alloc;
  ExpertBuffer expert;
  nn::RunningMeanStd norm;
};

}  // namespace uavmec::rl::testing
