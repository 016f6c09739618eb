// What the learner core tells a run that waits (the batch it needs and who has not sent it), the
// expert buffer's fill limit as the core reports it, and the fallback-slot count, each by values.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "rl/learner_core.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::Rollout;
using testing::SmallConfig;
using Senders = std::vector<std::pair<int, int>>;

// `count` expert pairs for `uav` whose observation values are first, first + 1, ...: pair k's
// observation is all (first + k), so the checkpointed buffer shows which pairs were kept.
ExpertSamples Expert(const LearnerCore& core, int uav, int first, int count) {
  ExpertSamples s;
  s.obs_dim = core.obs_dim();
  s.flight_dim = kFlightDim;
  s.alloc_dim = core.alloc_dim();
  s.uav = uav;
  s.count = count;
  for (int k = 0; k < count; ++k) {
    s.obs.insert(s.obs.end(), core.obs_dim(), static_cast<float>(first + k));
    s.flight.insert(s.flight.end(), kFlightDim, 0.25f);
    s.alloc.insert(s.alloc.end(), core.alloc_dim(), 1.0f / core.alloc_dim());
  }
  return s;
}

TEST(LearnerCoreWaits, SyncMissingSendersListsExactlyTheAbsentInGroupUavOrder) {
  LearnerCore core(WithAlgorithm(SmallConfig("run { groups: 2 }"), "ppo"));
  EXPECT_EQ(core.NeededBatch(), 0);
  const Senders all = {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {1, 0}, {1, 1}, {1, 2}, {1, 3}};
  EXPECT_EQ(core.MissingSenders(), all);
  auto g0 = Rollout(core, 0, 0), g1 = Rollout(core, 0, 1);
  EXPECT_EQ(core.AddTrajectory(g1[2]), "");
  EXPECT_EQ(core.AddTrajectory(g0[3]), "");
  EXPECT_EQ(core.AddTrajectory(g1[0]), "");
  EXPECT_EQ(core.AddTrajectory(g0[1]), "");
  EXPECT_EQ(core.MissingSenders(), (Senders{{0, 0}, {0, 2}, {1, 1}, {1, 3}}));
  // A dropped trajectory is not pending: its sender is still missing.
  Trajectory wrong_group = g0[0];
  wrong_group.group = 5;
  EXPECT_EQ(core.AddTrajectory(wrong_group), "group");
  EXPECT_EQ(core.MissingSenders(), (Senders{{0, 0}, {0, 2}, {1, 1}, {1, 3}}));

  for (int u : {0, 2}) EXPECT_EQ(core.AddTrajectory(g0[u]), "");
  for (int u : {1, 3}) EXPECT_EQ(core.AddTrajectory(g1[u]), "");
  EXPECT_TRUE(core.MissingSenders().empty());
  EXPECT_EQ(core.UpdateReady().size(), 4u);
  // Batch 0 is consumed: the run now needs batch 1 from everyone.
  EXPECT_EQ(core.NeededBatch(), 1);
  EXPECT_EQ(core.MissingSenders(), all);
}

// Under sync_lag 1, batch 1 may be pending before batch 0: it does not stand in for batch 0.
TEST(LearnerCoreWaits, MissingSendersCountsOnlyTheNeededBatch) {
  LearnerCore core(WithAlgorithm(SmallConfig("run { groups: 2 sync_lag: 1 }"), "ppo"));
  for (const auto& t : Rollout(core, 1, 0)) EXPECT_EQ(core.AddTrajectory(t), "");
  const auto b0g1 = Rollout(core, 0, 1);
  EXPECT_EQ(core.AddTrajectory(b0g1[3]), "");
  EXPECT_EQ(core.NeededBatch(), 0);
  EXPECT_EQ(core.MissingSenders(),
            (Senders{{0, 0}, {0, 1}, {0, 2}, {0, 3}, {1, 0}, {1, 1}, {1, 2}}));
}

// With one shared agent every UAV's trajectory waits in the same list: the sender's uav counts.
TEST(LearnerCoreWaits, MissingSendersWithParameterSharing) {
  LearnerCore core(WithAlgorithm(SmallConfig("network { share_parameters: true }"), "ppo"));
  auto batch = Rollout(core, 0);
  EXPECT_EQ(core.AddTrajectory(batch[2]), "");
  EXPECT_EQ(core.MissingSenders(), (Senders{{0, 0}, {0, 1}, {0, 3}}));
}

TEST(LearnerCoreWaits, AsyncNeedsNoBatchInParticular) {
  LearnerCore core(WithAlgorithm(SmallConfig("run { sync: false groups: 2 }"), "ppo"));
  EXPECT_EQ(core.NeededBatch(), -1);
  EXPECT_TRUE(core.MissingSenders().empty());
  auto batch = Rollout(core, 0);
  EXPECT_EQ(core.AddTrajectory(batch[0]), "");
  EXPECT_EQ(core.NeededBatch(), -1);
  EXPECT_TRUE(core.MissingSenders().empty());
}

// expert_buffer_episodes 1 x 6 slots: 6 pairs per agent, 24 over the four.
TEST(LearnerCoreExpert, RefusesPastTheFillAsExpertOverflowAndKeepsThePartThatFits) {
  LearnerCore core(WithAlgorithm(SmallConfig("gail { expert_buffer_episodes: 1 }"), "dppoil"));
  EXPECT_EQ(core.expert_fill().samples, 0);
  EXPECT_EQ(core.expert_fill().capacity, 24);
  EXPECT_EQ(core.AddExpertSamples(Expert(core, 2, 0, 4)), "");
  EXPECT_EQ(core.expert_fill().samples, 4);
  // Pairs 4 and 5 fit, 6 and 7 do not: the set is kept in part, not refused.
  EXPECT_EQ(core.AddExpertSamples(Expert(core, 2, 4, 4)), "");
  EXPECT_EQ(core.expert_fill().samples, 6);
  EXPECT_EQ(core.drops().count("expert_overflow"), 0u);
  EXPECT_EQ(core.AddExpertSamples(Expert(core, 2, 50, 1)), "expert_overflow");
  EXPECT_EQ(core.AddExpertSamples(Expert(core, 2, 60, 3)), "expert_overflow");
  EXPECT_EQ(core.drops().at("expert_overflow"), 2);
  EXPECT_EQ(core.expert_fill().samples, 6);
  // An empty set overflows nothing.
  EXPECT_EQ(core.AddExpertSamples(Expert(core, 2, 70, 0)), "");
  EXPECT_EQ(core.drops().at("expert_overflow"), 2);
  // Other agents' buffers still take pairs.
  EXPECT_FALSE(core.ExpertBufferFull());
  EXPECT_EQ(core.AddExpertSamples(Expert(core, 0, 10, 3)), "");
  EXPECT_EQ(core.expert_fill().samples, 9);

  const checkpoint::Checkpoint c = core.ToCheckpoint();
  const checkpoint::ExpertState& kept = c.agents(2).expert();
  ASSERT_EQ(kept.size(), 6);
  ASSERT_EQ(kept.obs_size(), 6 * core.obs_dim());
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(kept.obs(k * core.obs_dim()), static_cast<float>(k)) << k;
    EXPECT_EQ(kept.obs((k + 1) * core.obs_dim() - 1), static_cast<float>(k)) << k;
  }
  EXPECT_EQ(c.agents(0).expert().size(), 3);
  EXPECT_EQ(c.agents(0).expert().obs(0), 10.0f);
  EXPECT_EQ(c.agents(1).expert().size(), 0);
}

// Expert pairs of a UAV outside the run or of another shape are dropped whole, each counted under
// its cause, and the buffers keep nothing of them.
TEST(LearnerCoreExpert, AForeignUavOrShapeIsDroppedByCause) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "dppoil"));
  const int uavs = config::ToSimParams(core.config()).num_uavs;
  struct Case {
    const char* name;
    void (*breaks)(ExpertSamples*, int uavs);
    const char* cause;
  };
  const Case cases[] = {
      {"UAV past the last", [](ExpertSamples* s, int n) { s->uav = n; }, "expert_uav"},
      {"negative UAV", [](ExpertSamples* s, int) { s->uav = -1; }, "expert_uav"},
      {"obs_dim", [](ExpertSamples* s, int) { s->obs_dim += 1; }, "expert_dims"},
      {"alloc_dim", [](ExpertSamples* s, int) { s->alloc_dim -= 1; }, "expert_dims"},
      {"flight_dim", [](ExpertSamples* s, int) { s->flight_dim = 3; }, "expert_dims"},
      {"obs values", [](ExpertSamples* s, int) { s->obs.pop_back(); }, "expert_dims"},
      {"flight values", [](ExpertSamples* s, int) { s->flight.push_back(0); }, "expert_dims"},
      {"alloc values", [](ExpertSamples* s, int) { s->alloc.pop_back(); }, "expert_dims"},
      {"count", [](ExpertSamples* s, int) { s->count += 1; }, "expert_dims"},
  };
  std::map<std::string, std::int64_t> expected;
  for (const Case& c : cases) {
    ExpertSamples s = Expert(core, 1, 0, 3);
    c.breaks(&s, uavs);
    EXPECT_EQ(core.AddExpertSamples(s), c.cause) << c.name;
    ++expected[c.cause];
    EXPECT_EQ(core.drops().at(c.cause), expected[c.cause]) << c.name;
    EXPECT_EQ(core.expert_fill().samples, 0) << c.name;
  }
  EXPECT_EQ(core.AddExpertSamples(Expert(core, uavs - 1, 0, 3)), "");
  EXPECT_EQ(core.expert_fill().samples, 3);
}

TEST(LearnerCoreExpert, CheckpointKeepsTheExpertBuffer) {
  const config::RunConfig cfg =
      WithAlgorithm(SmallConfig("gail { expert_buffer_episodes: 1 }"), "dppoil");
  LearnerCore partial(cfg);
  EXPECT_EQ(partial.AddExpertSamples(Expert(partial, 1, 40, 5)), "");
  LearnerCore resumed_partial(cfg);
  resumed_partial.Restore(partial.ToCheckpoint());
  EXPECT_EQ(resumed_partial.expert_fill().samples, 5);
  EXPECT_FALSE(resumed_partial.ExpertBufferFull());
  const checkpoint::Checkpoint again = resumed_partial.ToCheckpoint();
  const checkpoint::ExpertState& back = again.agents(1).expert();
  ASSERT_EQ(back.size(), 5);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(back.obs(k * partial.obs_dim()), 40.0f + k);

  LearnerCore full(cfg);
  for (int u = 0; u < 4; ++u) EXPECT_EQ(full.AddExpertSamples(Expert(full, u, 100 * u, 6)), "");
  ASSERT_TRUE(full.ExpertBufferFull());
  LearnerCore resumed(cfg);
  resumed.Restore(full.ToCheckpoint());
  // Without any refill: the resumed learner needs no expert generator.
  EXPECT_TRUE(resumed.ExpertBufferFull());
  EXPECT_EQ(resumed.expert_fill().samples, 24);
  EXPECT_EQ(resumed.AddExpertSamples(Expert(resumed, 3, 900, 1)), "expert_overflow");
  EXPECT_EQ(resumed.ToCheckpoint().agents(3).expert().obs(0), 300.0f);
}

TEST(LearnerCoreFallback, SumsAcceptedTrajectoriesAndSurvivesACheckpoint) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig(), "ppo");
  LearnerCore core(cfg);
  EXPECT_EQ(core.fallback_slots(), 0);
  auto batch = Rollout(core, 0);
  batch[0].fallback_slots = 3;
  batch[2].fallback_slots = 5;
  EXPECT_EQ(core.AddTrajectory(batch[0]), "");
  EXPECT_EQ(core.AddTrajectory(batch[2]), "");
  EXPECT_EQ(core.fallback_slots(), 8);
  // Dropped trajectories' slots were never played into a batch: they do not count.
  EXPECT_EQ(core.AddTrajectory(batch[2]), "duplicate");
  Trajectory bad_uav = batch[1];
  bad_uav.uav = 9;
  bad_uav.fallback_slots = 100;
  EXPECT_EQ(core.AddTrajectory(bad_uav), "uav");
  Trajectory future = batch[1];
  future.policy_version = 4;
  future.fallback_slots = 40;
  EXPECT_EQ(core.AddTrajectory(future), "future");
  EXPECT_EQ(core.fallback_slots(), 8);

  const checkpoint::Checkpoint c = core.ToCheckpoint();
  EXPECT_EQ(c.counters().fallback_slots(), 8);
  // Restored into a core that counted some of its own: the checkpoint's count replaces it.
  LearnerCore resumed(cfg);
  auto other = Rollout(resumed, 0);
  other[3].fallback_slots = 4;
  EXPECT_EQ(resumed.AddTrajectory(other[3]), "");
  resumed.Restore(c);
  EXPECT_EQ(resumed.fallback_slots(), 8);
  other[1].fallback_slots = 1;
  EXPECT_EQ(resumed.AddTrajectory(other[1]), "");
  EXPECT_EQ(resumed.fallback_slots(), 9);
}

}  // namespace
}  // namespace uavmec::rl
