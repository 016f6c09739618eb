#include "rl/learner_core.h"

#include <gtest/gtest.h>

#include <cmath>

#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::FillExpert;
using testing::Rollout;
using testing::Round;
using testing::SmallConfig;

TEST(LearnerCore, AsyncUpdatesEachUavOnceItsBatchIsCompleteAndVersionsAdvance) {
  LearnerCore core(WithAlgorithm(SmallConfig("run { sync: false }"), "ppo"));
  const ActorWeights before = core.Weights(2);
  auto batch = Rollout(core, 0);
  for (int u = 0; u < 3; ++u) EXPECT_EQ(core.AddTrajectory(std::move(batch[u])), "");
  // UAV 3's batch is missing: only agents 0..2 update.
  const auto stats = core.UpdateReady();
  EXPECT_EQ(stats.size(), 3u);
  EXPECT_EQ(core.version(0), 1);
  EXPECT_EQ(core.version(3), 0);
  EXPECT_NE(core.Weights(2).flight, before.flight);
  EXPECT_NE(core.Weights(2).alloc, before.alloc);
  EXPECT_EQ(core.AddTrajectory(std::move(batch[3])), "");
  EXPECT_EQ(core.UpdateReady().size(), 1u);
  EXPECT_EQ(core.version(3), 1);
  for (const auto& s : stats) {
    EXPECT_TRUE(std::isfinite(s.Get("value_loss")));
    EXPECT_GE(s.Get("approx_kl_flight"), 0.0);
    EXPECT_GE(s.Get("clip_fraction_alloc"), 0.0);
    EXPECT_LE(s.Get("clip_fraction_alloc"), 1.0);
    EXPECT_EQ(s.samples, 2 * 6);
    EXPECT_FALSE(s.Has("intrinsic_reward"));  // PPO: no discriminator
  }
}

TEST(LearnerCore, SyncWaitsForEveryAgentAndAssemblesInAFixedOrder) {
  const config::RunConfig cfg = SmallConfig("run { groups: 2 }");
  LearnerCore a(WithAlgorithm(cfg, "ppo")), b(WithAlgorithm(cfg, "ppo"));
  auto g0 = Rollout(a, 0, 0), g1 = Rollout(a, 0, 1);
  for (int u = 0; u < 4; ++u) EXPECT_EQ(a.AddTrajectory(g0[u]), "");
  EXPECT_TRUE(a.UpdateReady().empty());  // every agent needs both groups
  for (int u = 0; u < 3; ++u) EXPECT_EQ(a.AddTrajectory(g1[u]), "");
  EXPECT_TRUE(a.UpdateReady().empty());  // the barrier: agent 3 is not ready
  EXPECT_EQ(a.AddTrajectory(g1[3]), "");
  const auto stats = a.UpdateReady();
  ASSERT_EQ(stats.size(), 4u);
  EXPECT_EQ(stats[0].samples, 2 * 2 * 6);
  // The other arrival order gives the same weights.
  for (int u = 3; u >= 0; --u) {
    b.AddTrajectory(g1[u]);
    b.AddTrajectory(g0[u]);
  }
  ASSERT_EQ(b.UpdateReady().size(), 4u);
  for (int u = 0; u < 4; ++u) EXPECT_EQ(a.Weights(u).flight, b.Weights(u).flight);
  Trajectory bad_group = g0[0];
  bad_group.group = 2;
  EXPECT_EQ(a.AddTrajectory(bad_group), "group");
}

// run.sync_lag 1: batch b + 1 (played with version b) may arrive before batch b is consumed. Sync
// mode consumes batch v at version v whatever the arrival order, and refuses batches it consumed
// already, batches past the lag and a second copy of a pending one.
TEST(LearnerCore, PipelinedSyncConsumesBatchesByIndex) {
  const config::RunConfig cfg = SmallConfig("run { sync_lag: 1 }");
  LearnerCore a(WithAlgorithm(cfg, "ppo")), b(WithAlgorithm(cfg, "ppo"));
  const auto batch0 = Rollout(a, 0), batch1 = Rollout(a, 1);  // both with version 0
  for (const auto& t : batch1) EXPECT_EQ(a.AddTrajectory(t), "");
  EXPECT_TRUE(a.UpdateReady().empty());  // batch 0 first
  EXPECT_EQ(a.AddTrajectory(batch1[2]), "duplicate");
  EXPECT_EQ(a.AddTrajectory(Rollout(a, 2)[0]), "future");  // batch 2 needs version >= 1
  for (const auto& t : batch0) EXPECT_EQ(a.AddTrajectory(t), "");
  ASSERT_EQ(a.UpdateReady().size(), 4u);
  EXPECT_EQ(a.version(0), 1);
  ASSERT_EQ(a.UpdateReady().size(), 4u);  // batch 1 was pending
  EXPECT_EQ(a.version(0), 2);
  EXPECT_TRUE(a.UpdateReady().empty());
  EXPECT_EQ(a.AddTrajectory(batch0[1]), "stale");  // consumed already: a replay
  EXPECT_EQ(a.drops().at("duplicate"), 1);
  EXPECT_EQ(a.drops().at("future"), 1);
  EXPECT_EQ(a.drops().at("stale"), 1);
  // The same batches in the order they were played give the same weights.
  for (const auto& t : batch0) b.AddTrajectory(t);
  ASSERT_EQ(b.UpdateReady().size(), 4u);
  for (const auto& t : batch1) b.AddTrajectory(t);
  ASSERT_EQ(b.UpdateReady().size(), 4u);
  for (int u = 0; u < 4; ++u) EXPECT_EQ(a.Weights(u).flight, b.Weights(u).flight);
}

// With two worlds, batch 1 of one world can be in before batch 0 of the other, all played with
// version 0: counting pending trajectories would take world 0's batches 0 and 1 as an update.
TEST(LearnerCore, PipelinedSyncWaitsForEveryWorldOfTheBatch) {
  const config::RunConfig cfg = SmallConfig("run { sync_lag: 1 groups: 2 }");
  LearnerCore a(WithAlgorithm(cfg, "ppo")), b(WithAlgorithm(cfg, "ppo"));
  const auto b0g0 = Rollout(a, 0, 0), b0g1 = Rollout(a, 0, 1), b1g0 = Rollout(a, 1, 0),
             b1g1 = Rollout(a, 1, 1);
  for (const auto* batch : {&b0g0, &b1g0, &b1g1}) {
    for (const auto& t : *batch) EXPECT_EQ(a.AddTrajectory(t), "");
  }
  EXPECT_TRUE(a.UpdateReady().empty());  // batch 0 of world 1 is missing
  for (const auto& t : b0g1) EXPECT_EQ(a.AddTrajectory(t), "");
  ASSERT_EQ(a.UpdateReady().size(), 4u);
  ASSERT_EQ(a.UpdateReady().size(), 4u);
  EXPECT_EQ(a.version(0), 2);
  for (const auto* batch : {&b0g0, &b0g1}) {
    for (const auto& t : *batch) b.AddTrajectory(t);
  }
  ASSERT_EQ(b.UpdateReady().size(), 4u);
  for (const auto* batch : {&b1g0, &b1g1}) {
    for (const auto& t : *batch) b.AddTrajectory(t);
  }
  ASSERT_EQ(b.UpdateReady().size(), 4u);
  for (int u = 0; u < 4; ++u) EXPECT_EQ(a.Weights(u).alloc, b.Weights(u).alloc);
}

TEST(LearnerCore, DropsBadTrajectoriesByCause) {
  LearnerCore core(WithAlgorithm(SmallConfig("ppo { max_policy_lag: 1 }"), "ppo"));
  auto batch = Rollout(core, 0);
  Trajectory bad_uav = batch[0];
  bad_uav.uav = 7;
  EXPECT_EQ(core.AddTrajectory(bad_uav), "uav");
  Trajectory bad_dims = batch[0];
  bad_dims.obs.pop_back();
  EXPECT_EQ(core.AddTrajectory(bad_dims), "dims");
  Trajectory bad_replicas = batch[0];
  bad_replicas.replicas = 3;
  EXPECT_EQ(core.AddTrajectory(bad_replicas), "dims");
  Trajectory future = batch[0];
  future.policy_version = 5;
  EXPECT_EQ(core.AddTrajectory(future), "future");
  // Two updates later, version-0 data is 2 > max_policy_lag versions old.
  Round(core, 0);
  Round(core, 1);
  Trajectory stale = batch[0];
  EXPECT_EQ(core.AddTrajectory(stale), "stale");
  EXPECT_EQ(core.drops().at("uav"), 1);
  EXPECT_EQ(core.drops().at("dims"), 2);
  EXPECT_EQ(core.drops().at("future"), 1);
  EXPECT_EQ(core.drops().at("stale"), 1);
  EXPECT_TRUE(core.UpdateReady().empty());  // nothing bad entered a batch
}

TEST(LearnerCore, DppoilTrainsTheDiscriminatorAndMixesTheIntrinsicReward) {
  LearnerCore core(
      WithAlgorithm(SmallConfig("gail { expert_buffer_episodes: 4 alpha: 10 }"), "dppoil"));
  EXPECT_FALSE(core.ExpertBufferFull());
  FillExpert(core);
  EXPECT_TRUE(core.ExpertBufferFull());
  const auto stats = Round(core, 0);
  ASSERT_EQ(stats.size(), 4u);
  for (const auto& s : stats) {
    EXPECT_GT(s.Get("disc_loss"), 0.0);
    EXPECT_LT(s.Get("intrinsic_reward"), 0.0);    // log D <= 0
    EXPECT_GE(s.Get("intrinsic_reward"), -10.0);  // clipped at -10
    EXPECT_DOUBLE_EQ(s.Get("alpha"), 10.0);
  }
  // Linear decay to 0 over the first half of run.episodes (40): 2 episodes consumed so far.
  for (const auto& s : Round(core, 1))
    EXPECT_NEAR(s.Get("alpha"), 10.0 * (1.0 - 2.0 / 20.0), 1e-12);
}

TEST(LearnerCore, TheDiscriminatorLearnsToTellTheExpertFromTheAgent) {
  // alpha 0: the agent does not chase the expert, so the classes stay apart.
  LearnerCore core(
      WithAlgorithm(SmallConfig("gail { expert_buffer_episodes: 8 gradient_penalty: 0 alpha: 0 } "
                                "run { episodes: 400 }"),
                    "dppoil"));
  FillExpert(core);
  double first = 0, last = 0;  // mean accuracy over the agents: first round, last ten rounds
  for (int k = 0; k < 40; ++k) {
    const auto stats = Round(core, k);
    double acc = 0;
    for (const auto& s : stats) acc += s.Get("disc_accuracy") / stats.size();
    if (k == 0) first = acc;
    if (k >= 30) last += acc / 10;
  }
  EXPECT_GT(last, first + 0.15);
  EXPECT_GT(last, 0.75);
}

TEST(LearnerCore, ParameterSharingKeepsOneAgentForAllUavs) {
  LearnerCore core(WithAlgorithm(SmallConfig("network { share_parameters: true }"), "ppo"));
  auto batch = Rollout(core, 0);
  for (int u = 0; u < 3; ++u) core.AddTrajectory(std::move(batch[u]));
  EXPECT_TRUE(core.UpdateReady().empty());  // the shared agent waits for every UAV
  core.AddTrajectory(std::move(batch[3]));
  const auto stats = core.UpdateReady();
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_EQ(stats[0].samples, 4 * 2 * 6);
  EXPECT_EQ(core.Weights(0).flight, core.Weights(3).flight);
  EXPECT_EQ(core.Weights(3).uav, 3);
  EXPECT_EQ(core.version(2), 1);
}

TEST(LearnerCore, ActorWeightsRoundTripAndRefuseOtherShapes) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  Round(core, 0);
  const ActorWeights w = core.Weights(1);
  Actor actor(core.obs_dim(), core.alloc_dim(), 64, 2);
  actor.ImportWeights(w);
  const ActorWeights back = actor.ExportWeights(1, w.version);
  EXPECT_EQ(back.flight, w.flight);
  EXPECT_EQ(back.alloc, w.alloc);
  for (std::size_t d = 0; d < w.obs_mean.size(); ++d) {
    EXPECT_FLOAT_EQ(back.obs_mean[d], w.obs_mean[d]);
    EXPECT_FLOAT_EQ(back.obs_var[d], w.obs_var[d]);
  }
  Actor other(core.obs_dim(), core.alloc_dim(), 32, 2);
  EXPECT_THROW(other.ImportWeights(w), std::invalid_argument);
  ActorWeights short_w = w;
  short_w.alloc.pop_back();
  EXPECT_THROW(actor.ImportWeights(short_w), std::invalid_argument);
}

}  // namespace
}  // namespace uavmec::rl

namespace uavmec::rl {
namespace {

using testing::Rollout;
using testing::Round;
using testing::SmallConfig;

// MAPPO's critic sees the joint observation: agent 0's update depends on the other UAVs'
// observations, which PPO's agent 0 never reads.
TEST(LearnerCore, MappoAgentsLearnFromTheJointObservation) {
  for (const char* algo : {"ppo", "mappo"}) {
    const config::RunConfig cfg = WithAlgorithm(SmallConfig(), algo);
    LearnerCore a(cfg), b(cfg);
    auto batch = Rollout(a, 0);
    auto other = batch;
    for (float& x : other[1].obs) x *= 0.5f;  // UAV 1 saw something else
    for (auto& t : batch) a.AddTrajectory(t);
    for (auto& t : other) b.AddTrajectory(t);
    ASSERT_EQ(a.UpdateReady().size(), 4u);
    ASSERT_EQ(b.UpdateReady().size(), 4u);
    if (std::string(algo) == "ppo") {
      EXPECT_EQ(a.Weights(0).flight, b.Weights(0).flight) << algo;
    } else {
      EXPECT_NE(a.Weights(0).flight, b.Weights(0).flight) << algo;
    }
    EXPECT_NE(a.Weights(1).alloc, b.Weights(1).alloc) << algo;  // its own data changed
  }
}

// Async MAPPO never trains on a half-joined world: it waits until every UAV of a world is in,
// updates every agent together, and counts a trajectory whose world never completed.
TEST(LearnerCore, AsyncMappoUpdatesOnWholeWorldsOnly) {
  LearnerCore core(
      WithAlgorithm(SmallConfig("run { sync: false } ppo { max_policy_lag: 1 }"), "mappo"));
  auto world0 = Rollout(core, 0);
  auto lone = Rollout(core, 5);  // a world of which only UAV 2 will ever arrive
  EXPECT_EQ(core.AddTrajectory(lone[2]), "");
  for (int u = 0; u < 3; ++u) EXPECT_EQ(core.AddTrajectory(world0[u]), "");
  EXPECT_TRUE(core.UpdateReady().empty());  // UAV 3 of world 0 is missing
  EXPECT_EQ(core.AddTrajectory(world0[3]), "");
  const auto stats = core.UpdateReady();
  ASSERT_EQ(stats.size(), 4u);
  for (int u = 0; u < 4; ++u) EXPECT_EQ(core.version(u), 1);
  EXPECT_TRUE(core.UpdateReady().empty());  // the lone trajectory stays pending
  Round(core, 1);
  EXPECT_EQ(core.version(0), 2);
  Round(core, 2);  // version 3: the lone version-0 trajectory is now 3 > 1 versions old
  EXPECT_EQ(core.drops().at("incomplete_world"), 1);
  EXPECT_EQ(core.drops().count("stale"), 0u);
}

TEST(LearnerCore, SyncMappoResultDoesNotDependOnArrivalOrder) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig("run { groups: 2 }"), "mappo");
  LearnerCore a(cfg), b(cfg);
  auto g0 = Rollout(a, 0, 0), g1 = Rollout(a, 0, 1);
  for (int u = 0; u < 4; ++u) {
    a.AddTrajectory(g0[u]);
    a.AddTrajectory(g1[u]);
  }
  for (int u = 3; u >= 0; --u) {
    b.AddTrajectory(g1[u]);
    b.AddTrajectory(g0[u]);
  }
  const auto stats = a.UpdateReady();
  ASSERT_EQ(stats.size(), 4u);
  EXPECT_EQ(stats[0].samples, 2 * 2 * 6);
  EXPECT_GT(stats[0].Get("value_loss"), 0.0);
  ASSERT_EQ(b.UpdateReady().size(), 4u);
  for (int u = 0; u < 4; ++u) EXPECT_EQ(a.Weights(u).flight, b.Weights(u).flight);
}

}  // namespace
}  // namespace uavmec::rl

namespace uavmec::rl {
namespace {

// Target-KL early stopping per policy: a tiny limit stops each policy after its first epoch and
// leaves the critic's steps as they are; 0 disables it.
TEST(LearnerCore, TargetKlStopsEachPolicyAfterOneEpochAndNeverTheCritic) {
  for (const double target : {1e-9, 0.0}) {
    SCOPED_TRACE(target);
    config::RunConfig cfg =
        WithAlgorithm(testing::SmallConfig("ppo { epochs: 5 minibatches: 2 }"), "ppo");
    cfg.mutable_ppo()->set_target_kl(target);
    LearnerCore core(cfg);
    const auto stats = testing::Round(core, 0);
    ASSERT_EQ(stats.size(), 4u);
    const double epochs = target > 0 ? 1.0 : 5.0;
    for (const auto& s : stats) {
      EXPECT_EQ(s.Get("flight_epochs"), epochs);
      EXPECT_EQ(s.Get("alloc_epochs"), epochs);
    }
    const checkpoint::Checkpoint c = core.ToCheckpoint();
    for (const auto& agent : c.agents()) {
      ASSERT_EQ(agent.networks(2).name(), "critic");
      EXPECT_EQ(agent.networks(2).adam().step(), 5 * 2);  // every epoch, every minibatch
      EXPECT_EQ(agent.networks(0).adam().step(), static_cast<int>(epochs) * 2);
    }
  }
}

}  // namespace
}  // namespace uavmec::rl
