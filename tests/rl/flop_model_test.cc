// The FLOP model every training run and uavmec_bench_learner report (rl/flop_model.h), pinned by
// hand counts on networks small enough to count layer by layer.
//
// Convention (the bench's): a layer in -> out on one sample costs 2 in out forward; backward as
// much again for dW and as much for dX, except the first layer's dX. Layer by layer:
//   flight [3, 4, 2]: F = 2(3x4) + 2(4x2) = 24 + 16 = 40; FB = 40 + 40 (dW) + 16 (dX above the
//                     first layer) = 96
//   alloc  [3, 4, 3]: F = 24 + 24 = 48; FB = 48 + 48 + 24 = 120
//   critic [3, 4, 1]: F = 24 + 8 = 32; FB = 32 + 32 + 8 = 72
//   MAPPO joint critic [2 x 3 = 6, 5, 2]: F = 60 + 20 = 80; FB = 80 + 80 + 20 = 180
//   discriminator [3 + 2 + 3 = 8, 4, 1]: F = 64 + 8 = 72; FB = 72 + 72 + 8 = 152
//   DDPG critic [3 + 5 = 8, 5, 1]: F = 80 + 10 = 90; FB = 90 + 90 + 10 = 190; back to the 5
//                     action rows only: 10 (dX of layer 2) + 2(5x5) = 60
//   MADDPG critic [2 x 8 = 16, 5, 1]: F = 160 + 10 = 170; FB = 170 + 170 + 10 = 350; back to 5
//                     rows: 10 + 50 = 60
#include "rl/flop_model.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "config/config.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

AgentLayout Tiny() {
  AgentLayout l;
  l.num_uavs = 2;
  l.obs_dim = 3;
  l.alloc_dim = 3;
  l.slots = 5;
  l.replicas = 2;
  l.groups = 1;
  return l;
}

config::RunConfig TinyConfig(config::Run::Algorithm algorithm) {
  config::RunConfig c = config::DefaultConfig();
  c.mutable_run()->set_algorithm(algorithm);
  c.mutable_network()->set_hidden(4);
  c.mutable_network()->set_layers(1);
  c.mutable_ppo()->set_epochs(4);
  c.mutable_mappo()->set_critic_hidden(5);
  c.mutable_ddpg()->set_hidden(5);
  c.mutable_ddpg()->set_minibatch(8);
  c.mutable_ddpg()->set_maddpg_minibatch(6);
  return c;
}

UpdateStats Ppo(int samples, double flight_epochs, double alloc_epochs) {
  UpdateStats s;
  s.samples = samples;
  s.Set("flight_epochs", flight_epochs);
  s.Set("alloc_epochs", alloc_epochs);
  return s;
}

TEST(FlopModel, NetworksCountedLayerByLayer) {
  EXPECT_EQ(ForwardFlop({3, 4, 2}), 40);
  EXPECT_EQ(ForwardBackwardFlop({3, 4, 2}), 96);
  EXPECT_EQ(ForwardBackwardFlop({3, 4, 3}), 120);
  EXPECT_EQ(ForwardBackwardFlop({6, 5, 2}), 180);
  EXPECT_EQ(BackwardToInputFlop({8, 5, 1}, 5), 60);
  EXPECT_EQ(BackwardToInputFlop({16, 5, 1}, 5), 60);
}

// Agent A: 10 samples, the flight policy stopped by target-KL after 2 of 4 epochs, the allocation
// after 3: 2 x 96 + 3 x 120 + 4 x 72 (the critic, every epoch) + 32 (its value pre-pass) = 872
// per sample, 8,720. Agent B: 20 samples, every epoch: 4 x 96 + 4 x 120 + 288 + 32 = 1,184,
// 23,680. The round: 32,400.
TEST(FlopModel, PpoCountsTheEpochsEachPolicyRan) {
  EXPECT_EQ(RoundFlop(TinyConfig(config::Run::PPO), Tiny(), {Ppo(10, 2, 3), Ppo(20, 4, 4)}), 32400);
}

// The policies as PPO without a critic of their own: 2 x 96 + 3 x 120 = 552 x 10 = 5,520 and
// 4 x 96 + 4 x 120 = 864 x 20 = 17,280; the joint critic on (10 + 20) / 2 = 15 joint columns,
// 4 x 180 + 80 = 800 each: 12,000. The round: 34,800.
TEST(FlopModel, MappoCountsTheJointCriticOncePerWorldColumn) {
  EXPECT_EQ(RoundFlop(TinyConfig(config::Run::MAPPO), Tiny(), {Ppo(10, 2, 3), Ppo(20, 4, 4)}),
            34800);
}

// Agent A: PPO's 872, one discriminator epoch with the gradient penalty, 2 x 152 + 5 x 72 = 664,
// and the reward pass (alpha > 0) 72: 1,608 x 10 = 16,080. Agent B: its steps skipped by the
// accuracy check, which cost two forwards (144), no reward (alpha 0): (1,184 + 144) x 20 =
// 26,560. The round: 42,640.
TEST(FlopModel, DppoilCountsTheDiscriminatorsWorkThatRan) {
  UpdateStats a = Ppo(10, 2, 3), b = Ppo(20, 4, 4);
  a.Set("disc_epochs", 1);
  a.Set("disc_skip_checked", 0);
  a.Set("alpha", 0.5);
  b.Set("disc_epochs", 0);
  b.Set("disc_skip_checked", 1);
  b.Set("alpha", 0);
  EXPECT_EQ(RoundFlop(TinyConfig(config::Run::DPPOIL), Tiny(), {a, b}), 42640);
  // Without the gradient penalty agent A's epoch is 2 x 152 = 304: 10 x (872 + 304 + 72) =
  // 12,480, and B stays 26,560.
  config::RunConfig no_penalty = TinyConfig(config::Run::DPPOIL);
  no_penalty.mutable_gail()->set_gradient_penalty(0);
  EXPECT_EQ(RoundFlop(no_penalty, Tiny(), {a, b}), 12480 + 26560);
}

UpdateStats Steps(double steps) {
  UpdateStats s;
  s.Set("gradient_steps", steps);
  return s;
}

// Per minibatch sample: the critic step 190, target and actor-step forwards 2 x 90, back to the
// action rows 60, the actor's two networks 96 + 120, the target actor 40 + 48: 734. Agent A's 3
// steps of 8: 17,616; agent B still in its warm-up (0 steps): 0.
TEST(FlopModel, DdpgCountsTheGradientStepsTaken) {
  EXPECT_EQ(RoundFlop(TinyConfig(config::Run::DDPG), Tiny(), {Steps(3), Steps(0)}), 17616);
}

// The joint critic: 350 + 2 x 170 + 60 + 96 + 120 + 40 + 48 = 1,054 per sample; 2 steps of 6 for
// each agent: 2 x 2 x 6 x 1,054 = 25,296.
TEST(FlopModel, MaddpgReadsTheJointCriticAndItsOwnMinibatch) {
  EXPECT_EQ(RoundFlop(TinyConfig(config::Run::MADDPG), Tiny(), {Steps(2), Steps(2)}), 25296);
}

TEST(FlopModel, StatsWithoutTheFigureItNeedsAreRefusedNamingIt) {
  try {
    RoundFlop(TinyConfig(config::Run::PPO), Tiny(), {Steps(2)});
    FAIL() << "PPO stats without epochs were counted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("flight_epochs"), std::string::npos) << e.what();
  }
}

// Every algorithm's real round reports what its count needs, and the count follows the epochs
// early stopping left: a target-KL so small that every policy stops after its first epoch.
TEST(FlopModel, EveryAlgorithmsRoundIsCountedWithTheEpochsItRan) {
  for (const char* algo : {"PPO", "DPPOIL", "MAPPO", "DDPG", "MADDPG"}) {
    SCOPED_TRACE(algo);
    LearnerCore core(testing::SmallConfig(std::string("run { algorithm: ") + algo +
                                          " } exploration { warmup_transitions: 0 }"
                                          " ddpg { minibatch: 8 maddpg_minibatch: 8 }"),
                     1);
    if (core.algorithm().needs_expert()) testing::FillExpert(core);
    const auto stats = testing::Round(core, 0);
    ASSERT_FALSE(stats.empty());
    const AgentLayout layout = AgentLayout::FromConfig(core.config());
    EXPECT_GT(RoundFlop(core.config(), layout, stats), 0);
  }
  LearnerCore core(testing::SmallConfig("ppo { target_kl: 1e-12 }"), 1);
  const auto stats = testing::Round(core, 0);
  ASSERT_EQ(stats[0].Get("flight_epochs"), 1.0);
  ASSERT_EQ(stats[0].Get("alloc_epochs"), 1.0);
  std::vector<UpdateStats> every_epoch = stats;
  for (auto& s : every_epoch) {
    s.Set("flight_epochs", core.config().ppo().epochs());
    s.Set("alloc_epochs", core.config().ppo().epochs());
  }
  const AgentLayout layout = AgentLayout::FromConfig(core.config());
  const auto sizes = [&](int out) {
    return LayerSizes(layout.obs_dim, core.config().network().hidden(),
                      core.config().network().layers(), out);
  };
  // What the epochs not run would have cost: (epochs - 1) x (FB(flight) + FB(alloc)) per sample.
  double skipped = 0;
  for (const auto& s : stats) {
    skipped +=
        s.samples * (core.config().ppo().epochs() - 1) *
        (ForwardBackwardFlop(sizes(kFlightDim)) + ForwardBackwardFlop(sizes(layout.alloc_dim)));
  }
  EXPECT_DOUBLE_EQ(
      RoundFlop(core.config(), layout, every_epoch) - RoundFlop(core.config(), layout, stats),
      skipped);
}

}  // namespace
}  // namespace uavmec::rl
