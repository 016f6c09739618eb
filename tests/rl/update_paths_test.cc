// Update paths of the learners, pinned by values worked out by hand or by what an update must not
// depend on: when PPO's observation normaliser takes each batch, the return scaler's episode
// streams, the allocation entropy bonus as a mean, the critic's figures under target-KL, MAPPO's
// per-UAV values of a shared agent, the discriminator's figures, skip rule, epochs, expert
// normalisation and masking, the off-policy targets (copies at the start, tanh, o'), replay
// layout, warm-up and clip norm, MADDPG's actor rows, the exploration schedule over groups and
// per-head noise, MADDPG's world wait, a restore's pending data, per-replica episode figures and a
// shared agent's expert buffer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "nn/distributions.h"
#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "rl/actor.h"
#include "rl/checkpoint_state.h"
#include "rl/ddpg.h"
#include "rl/expert_buffer.h"
#include "rl/gail.h"
#include "rl/maddpg.h"
#include "rl/mappo.h"
#include "rl/off_policy.h"
#include "rl/ppo.h"
#include "rl/worlds.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::AddExpertPairs;
using testing::DiscriminatorData;
using testing::Rollout;
using testing::SmallConfig;

std::vector<float> Copy(nn::Span<const float> s) { return {s.begin(), s.end()}; }

PpoAgent MakeAgent(const config::RunConfig& cfg) {
  const sim::SimParams p = config::ToSimParams(cfg);
  return PpoAgent(cfg, p.ObsDim(), p.AllocDim(), cfg.run().replicas(), /*own_critic=*/true, 1);
}

// PPO's observation normaliser: the first batch seeds it before the epochs, every later batch is
// added after its epochs, so the epochs see the normalisation the behaviour policy acted with.
// SmallConfig: 2 episodes x 6 slots = 12 agent steps a batch, so the count reads 12 after the
// first update (with that batch's mean), still 12 while the second one's epochs run, and 24 after
// it.
TEST(PpoNormaliser, SeedsOnTheFirstBatchAndAddsEachLaterOneAfterItsEpochs) {
  const config::RunConfig cfg = SmallConfig();
  LearnerCore core(WithAlgorithm(cfg, "ppo"));
  const Trajectory t0 = Rollout(core, 0)[0], t1 = Rollout(core, 1)[0];
  PpoAgent agent = MakeAgent(cfg);
  const nn::RunningMeanStd& norm = agent.actor().obs_norm();
  auto update = [&](const Trajectory& t) {
    PpoStats stats;
    agent.BeginUpdate({&t}, &stats);
    const double count_in_epochs = norm.count();
    agent.EstimateValues();
    agent.ComputeAdvantages(&stats);
    agent.Epochs(&stats);
    agent.EndUpdate();
    return count_in_epochs;
  };
  const int od = t0.obs_dim;
  // The first batch's mean of observation component 0, over its 12 columns.
  double mean0 = 0;
  for (int c = 0; c < 12; ++c) mean0 += t0.obs[c * od] / 12.0;
  EXPECT_EQ(update(t0), 12);
  EXPECT_EQ(norm.count(), 12);
  EXPECT_NEAR(norm.mean()[0], mean0, 1e-6);
  EXPECT_EQ(update(t1), 12);
  EXPECT_EQ(norm.count(), 24);
}

// Return scaling steps each episode of the batch as its own stream in time order; the agent's
// columns are episode-major (e x slots + t). Episode 0 earns 1 a slot and episode 1 nothing, with
// gamma 0.5: the running returns are 1, 1.5, 1.75, 1.875, 1.9375, 1.96875 and six 0s, population
// variance 12387 / 16384 = 0.75604248046875, so a reward of 1 scales to
// 1 / sqrt(0.75604248046875 + 1e-8) = 1.15007695. Streams read slot-major would each hold
// 1, 1, 1, 0, 0, 0 (variance 0.29115: 1.85328).
TEST(PpoReturnScaling, EachEpisodeIsItsOwnStreamInTimeOrder) {
  const config::RunConfig cfg = SmallConfig("ppo { gamma: 0.5 scale_returns: true }");
  LearnerCore core(WithAlgorithm(cfg, "ppo"));
  const Trajectory t = Rollout(core, 0)[0];
  PpoAgent agent = MakeAgent(cfg);
  PpoStats stats;
  agent.BeginUpdate({&t}, &stats);
  ASSERT_EQ(agent.columns(), 12);
  ASSERT_EQ(agent.slots(), 6);
  for (int c = 0; c < 12; ++c) agent.reward()[c] = c < 6 ? 1.0f : 0.0f;
  agent.ScaleRewards();
  for (int c = 0; c < 12; ++c) {
    EXPECT_NEAR(agent.reward()[c], c < 6 ? 1.1500769463761917 : 0.0, 1e-5) << c;
  }
}

// The entropy_alloc figure is the mean over every allocation step's minibatch, not the last
// one's: with learning_rate 1e-30 the head does not move, so over two equal minibatches of one
// epoch it is the mean Dirichlet entropy of all 12 columns. The head's weights are spread
// (N(0, 1)) so that the columns' entropies differ.
TEST(PpoUpdate, TheAllocationEntropyFigureIsTheMeanOverItsMinibatches) {
  const config::RunConfig cfg =
      SmallConfig("network { learning_rate: 1e-30 } ppo { epochs: 1 minibatches: 2 }");
  LearnerCore core(WithAlgorithm(cfg, "ppo"));
  const Trajectory t = Rollout(core, 0)[0];
  PpoAgent agent = MakeAgent(cfg);
  Rng spread(4);
  for (float& w : agent.actor().alloc().params()) w = static_cast<float>(spread.Normal());
  PpoStats stats;
  agent.BeginUpdate({&t}, &stats);
  Eigen::RowVectorXf entropy;
  nn::Dirichlet<float>::Entropy(agent.actor().alloc().Forward(agent.obs_normalized()), &entropy);
  ASSERT_EQ(entropy.size(), 12);
  const double whole = entropy.cast<double>().mean();
  ASSERT_GT(entropy.maxCoeff() - entropy.minCoeff(), 0.1);
  agent.EstimateValues();
  agent.ComputeAdvantages(&stats);
  agent.Epochs(&stats);
  EXPECT_NEAR(stats.entropy_alloc, whole, 1e-4 * (1 + std::abs(whole)));
}

// Replica `r` of `t` alone, as a one-replica trajectory.
Trajectory OneReplica(const Trajectory& t, int r) {
  Trajectory one = t;
  one.replicas = 1;
  one.Resize();
#define UAVMEC_COPY_REPLICA(name, wire, type, width, rule)               \
  for (int s = 0; s < t.slots; ++s) {                                    \
    const int w = t.Width(width);                                        \
    std::copy_n(&t.name[(s * t.replicas + r) * w], w, &one.name[s * w]); \
  }
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_COPY_REPLICA)
#undef UAVMEC_COPY_REPLICA
  std::copy_n(&t.episode[r * kNumEpisodeFields], kNumEpisodeFields, one.episode.data());
  return one;
}

// `t` with every replica replaced by replica 0.
Trajectory ReplicaZeroEverywhere(const Trajectory& t) {
  Trajectory same = t;
#define UAVMEC_SPREAD_REPLICA(name, wire, type, width, rule)                             \
  for (int s = 0; s < t.slots; ++s) {                                                    \
    const int w = t.Width(width);                                                        \
    for (int r = 1; r < t.replicas; ++r) {                                               \
      std::copy_n(&t.name[s * t.replicas * w], w, &same.name[(s * t.replicas + r) * w]); \
    }                                                                                    \
  }
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_SPREAD_REPLICA)
#undef UAVMEC_SPREAD_REPLICA
  return same;
}

// The allocation entropy bonus is c x the minibatch's mean entropy: one episode, and the same
// episode twice in one minibatch, give the same gradient. Every advantage equal (reward 1, value
// 0, lambda 0) normalises to 0, so only the bonus moves the allocation policy; Adam with an
// epsilon far above the gradient (1e3, lr 1) steps by g / (|g| + 1e3), about g / 1e3, and no
// clip (max_grad_norm 1e6) hides a gradient twice too large.
TEST(PpoUpdate, AllocationEntropyBonusIsAMeanOverTheMinibatch) {
  const std::string common =
      "network { learning_rate: 1 adam_epsilon: 1e3 max_grad_norm: 1e6 } "
      "ppo { gae_lambda: 0 entropy_coef_flight: 0 entropy_coef_alloc: 10 target_kl: 0 "
      "epochs: 1 minibatches: 1 } ";
  const config::RunConfig two = SmallConfig(common + "run { replicas: 2 }");
  const config::RunConfig one = SmallConfig(common + "run { replicas: 1 }");
  LearnerCore core(WithAlgorithm(two, "ppo"));
  const Trajectory twice = ReplicaZeroEverywhere(Rollout(core, 0)[0]);
  const Trajectory once = OneReplica(twice, 0);
  auto alloc_step = [](const config::RunConfig& cfg, const Trajectory& t) {
    PpoAgent agent = MakeAgent(cfg);
    const std::vector<float> before = Copy(agent.actor().alloc().params());
    PpoStats stats;
    agent.BeginUpdate({&t}, &stats);
    agent.reward().setConstant(1.0f);
    agent.values() = Eigen::RowVectorXf::Zero(agent.columns());
    agent.ComputeAdvantages(&stats);
    agent.Epochs(&stats);
    std::vector<double> step;
    const std::vector<float> after = Copy(agent.actor().alloc().params());
    for (std::size_t i = 0; i < after.size(); ++i) step.push_back(double(after[i]) - before[i]);
    return step;
  };
  const std::vector<double> a = alloc_step(one, once), b = alloc_step(two, twice);
  ASSERT_EQ(a.size(), b.size());
  std::vector<double> ratios;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::abs(a[i]) > 1e-6) ratios.push_back(b[i] / a[i]);
  }
  ASSERT_GT(ratios.size(), 1000u);
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  EXPECT_NEAR(ratios[ratios.size() / 2], 1.0, 0.02);
}

// Target-KL stops policies, never the critic, and the critic's figures are means over the
// critic's own steps: its ten steps (5 epochs x 2 minibatches) are the same whether the policies
// stop after one epoch (target 1e-9) or run all five (0), and so are value_loss and
// grad_norm_critic.
TEST(PpoUpdate, CriticFiguresAreMeansOverTheCriticsOwnSteps) {
  auto figures = [](double target_kl) {
    config::RunConfig cfg = SmallConfig("ppo { epochs: 5 minibatches: 2 }");
    cfg.mutable_ppo()->set_target_kl(target_kl);
    LearnerCore core(WithAlgorithm(cfg, "ppo"));
    const Trajectory t = Rollout(core, 0)[0];
    PpoAgent agent = MakeAgent(cfg);
    PpoStats stats;
    agent.BeginUpdate({&t}, &stats);
    agent.EstimateValues();
    agent.ComputeAdvantages(&stats);
    agent.Epochs(&stats);
    return stats;
  };
  const PpoStats stopped = figures(1e-9), full = figures(0);
  ASSERT_EQ(stopped.flight_epochs, 1.0);
  ASSERT_EQ(full.flight_epochs, 5.0);
  EXPECT_GT(full.value_loss, 0.0);
  EXPECT_DOUBLE_EQ(stopped.value_loss, full.value_loss);
  EXPECT_DOUBLE_EQ(stopped.grad_norm_critic, full.grad_norm_critic);
}

// MAPPO's values for an agent's GAE are the central critic's, before its update, on the
// normalised joint observation of the column's slot and replica, from the head of the column's
// UAV. With share_parameters one agent learns from every UAV, so its batch (UAVs in order, each
// episode-major: column (2 u + r) 6 + s) draws on all four heads. The first round seeds the joint
// normaliser with its own batch.
TEST(MappoUpdate, ASharedAgentsValuesComeFromEachUavsHeadOnTheNormalisedJointObservation) {
  const config::RunConfig cfg =
      WithAlgorithm(SmallConfig("network { share_parameters: true }"), "mappo");
  const AgentLayout layout = AgentLayout::FromConfig(cfg);
  ASSERT_EQ(layout.num_agents(), 1);
  Mappo mappo(cfg, layout);
  checkpoint::Checkpoint before;
  before.add_agents();
  mappo.Save(&before);
  ASSERT_EQ(before.algorithm_state().networks_size(), 1);
  const checkpoint::Network& saved = before.algorithm_state().networks(0);
  const int n = layout.num_uavs, od = layout.obs_dim;
  nn::Mlp<float> critic(LayerSizes(n * od, cfg.mappo().critic_hidden(), cfg.network().layers(), n));
  ASSERT_EQ(static_cast<std::size_t>(saved.params_size()), critic.num_params());
  std::copy(saved.params().begin(), saved.params().end(), critic.params().begin());

  LearnerCore core(cfg);
  const std::vector<Trajectory> batch = Rollout(core, 0);
  Round round;
  round.progress = {0, cfg.run().episodes()};
  round.batches.push_back({0, {}});
  for (const Trajectory& t : batch) round.batches[0].trajectories.push_back(&t);
  mappo.Update(round, [](int count, const std::function<void(int)>& task) {
    for (int i = 0; i < count; ++i) task(i);
  });

  nn::RunningMeanStd norm(n * od);
  norm.Update(mappo.joint_observations());
  Eigen::MatrixXf joint_n;
  norm.Normalize(mappo.joint_observations(), &joint_n);
  const Eigen::MatrixXf v = critic.Forward(joint_n);
  const Eigen::RowVectorXf& got = mappo.agent(0).values();
  const int replicas = cfg.run().replicas(), slots = batch[0].slots;
  ASSERT_EQ(got.size(), n * replicas * slots);
  for (int u = 0; u < n; ++u) {
    for (int r = 0; r < replicas; ++r) {
      for (int s = 0; s < slots; ++s) {
        EXPECT_NEAR(got[(u * replicas + r) * slots + s], v(u, r * slots + s), 1e-5)
            << "UAV " << u << " replica " << r << " slot " << s;
      }
    }
  }
}

// The joint observation normaliser takes each batch once: the first round seeds it before the
// epochs, later rounds add theirs after. SmallConfig: 2 replicas x 6 slots = 12 joint columns a
// round, so the count reads 12, then 24, and the mean is the mean over both rounds' columns.
TEST(MappoUpdate, TheJointNormaliserTakesEachRoundsObservationsOnce) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig(), "mappo");
  const AgentLayout layout = AgentLayout::FromConfig(cfg);
  Mappo mappo(cfg, layout);
  LearnerCore core(cfg);
  const auto serial = [](int count, const std::function<void(int)>& task) {
    for (int i = 0; i < count; ++i) task(i);
  };
  Eigen::MatrixXf seen[2];
  nn::RunningMeanStd first_round(layout.num_uavs * layout.obs_dim);
  for (int b = 0; b < 2; ++b) {
    const std::vector<Trajectory> batch = Rollout(core, b);
    Round round;
    round.progress = {b * cfg.run().replicas(), cfg.run().episodes()};
    for (int u = 0; u < layout.num_uavs; ++u) round.batches.push_back({u, {&batch[u]}});
    mappo.Update(round, serial);
    seen[b] = mappo.joint_observations();
    checkpoint::Checkpoint ckpt;
    for (int a = 0; a < layout.num_agents(); ++a) ckpt.add_agents();
    mappo.Save(&ckpt);
    ASSERT_EQ(ckpt.algorithm_state().stats_size(), 1);
    const checkpoint::RunningStats& stats = ckpt.algorithm_state().stats(0);
    ASSERT_EQ(seen[b].cols(), 12);
    EXPECT_EQ(stats.count(), 12.0 * (b + 1)) << "round " << b;
    if (b == 0) first_round.Update(seen[0]);
    if (b == 1) {
      // The second round's critic saw its observations through the first round's statistics
      // alone: they are added after its epochs, not before.
      Eigen::MatrixXf expected;
      first_round.Normalize(seen[1], &expected);
      EXPECT_TRUE(mappo.joint_observations_normalized().isApprox(expected, 1e-5f));
      ASSERT_EQ(stats.mean_size(), seen[1].rows());
      for (int d = 0; d < seen[1].rows(); ++d) {
        const double mean =
            (seen[0].row(d).cast<double>().sum() + seen[1].row(d).cast<double>().sum()) / 24.0;
        EXPECT_NEAR(stats.mean(d), mean, 1e-5) << d;
      }
    }
  }
}

// A discriminator that reads the first flight component only: one tanh unit h = tanh(f0), logit
// c h with c = ln 3 / tanh(0.5). An expert pair (flight 0.5) then has logit ln 3 and D = 3/4, an
// agent pair flying -0.5 logit -ln 3 and D = 1/4. The config needs network { hidden: 1 layers: 1 }.
void MakeFlightReader(GailDiscriminator* disc, int obs_dim) {
  nn::Mlp<float>& mlp = *disc->Network().mlp;
  ASSERT_EQ(mlp.num_layers(), 2);
  ASSERT_EQ(mlp.weight(0).rows(), 1);
  for (float& w : mlp.params()) w = 0.0f;
  mlp.weight(0)(0, obs_dim) = 1.0f;
  mlp.weight(1)(0, 0) = static_cast<float>(std::log(3.0) / std::tanh(0.5));
}

constexpr const char* kFlightReaderConfig =
    "network { hidden: 1 layers: 1 learning_rate: 1e-9 } ppo { minibatches: 1 } "
    "gail { epochs: 1 gradient_penalty: 0 }";

// The discriminator's figures are its step's, at the logits before the step: with every expert
// pair at D = 3/4 and every agent pair at D = 1/4, the mean expert D is 3/4, the mean agent D
// 1/4, every pair is told right, and the BCE is -(ln 3/4 + ln 3/4) / 2 = ln(4/3).
TEST(GailDiscriminatorFigures, EachSideByHandAtKnownLogits) {
  const config::RunConfig cfg = SmallConfig(kFlightReaderConfig);
  const DiscriminatorData b(cfg, 8, -0.5f);
  Rng init(11), rng(12);
  GailDiscriminator disc(cfg, b.obs_dim, b.alloc_dim, init);
  MakeFlightReader(&disc, b.obs_dim);
  const DiscriminatorFigures f =
      disc.Train(b.obs, b.obs_n, b.flight, b.alloc, b.expert, b.norm, rng);
  ASSERT_EQ(f.steps_skipped, 0);
  EXPECT_NEAR(f.expert_d, 0.75, 1e-6);
  EXPECT_NEAR(f.agent_d, 0.25, 1e-6);
  EXPECT_NEAR(f.accuracy, 1.0, 1e-12);
  EXPECT_NEAR(f.loss, std::log(4.0 / 3.0), 1e-6);
}

// gail.skip_accuracy is exclusive: D skips its step only while its accuracy on the batch is above
// it. Half of the 8 agent pairs fly like the expert (logit ln 3, told wrong) and half at -0.5
// (told right), with the 8 expert pairs all right: accuracy (8 + 4) / 16 = 0.75 exactly, so a
// limit of 0.75 steps and one of 0.74 skips.
TEST(GailDiscriminatorSkip, AnAccuracyEqualToTheLimitStillSteps) {
  auto skipped = [](double limit) {
    config::RunConfig cfg = SmallConfig(kFlightReaderConfig);
    cfg.mutable_gail()->set_skip_accuracy(limit);
    DiscriminatorData b(cfg, 8, -0.5f);
    for (int i = 0; i < 4; ++i) b.flight.col(i).setConstant(0.5f);
    Rng init(11), rng(12);
    GailDiscriminator disc(cfg, b.obs_dim, b.alloc_dim, init);
    MakeFlightReader(&disc, b.obs_dim);
    const DiscriminatorFigures f =
        disc.Train(b.obs, b.obs_n, b.flight, b.alloc, b.expert, b.norm, rng);
    if (f.steps_skipped == 0) {
      EXPECT_NEAR(f.accuracy, 0.75, 1e-12);
    }
    return f.steps_skipped;
  };
  EXPECT_EQ(skipped(0.75), 0);
  EXPECT_EQ(skipped(0.74), 1);
}

// The discriminator trains gail.epochs passes of ppo.minibatches steps each, not ppo.epochs:
// gail.epochs 2 with ppo { epochs: 3 minibatches: 2 } is 4 Adam steps.
TEST(GailDiscriminatorEpochs, StepsAreGailEpochsTimesMinibatches) {
  const config::RunConfig cfg =
      SmallConfig("ppo { epochs: 3 minibatches: 2 } gail { epochs: 2 gradient_penalty: 0 }");
  const DiscriminatorData b(cfg, 8, -0.5f);
  Rng init(11), rng(12);
  GailDiscriminator disc(cfg, b.obs_dim, b.alloc_dim, init);
  ASSERT_EQ(disc.Network().adam->step_count(), 0);
  disc.Train(b.obs, b.obs_n, b.flight, b.alloc, b.expert, b.norm, rng);
  EXPECT_EQ(disc.Network().adam->step_count(), 4);
}

// The expert pairs' observations go through the policy's normaliser, as the agent's do: on
// observations around 5 (uniform in [4, 6]) every expert column D saw holds the normalised
// observation of one of the expert samples, (x - mean) / sqrt(var + 1e-8), not the raw one.
TEST(GailDiscriminatorInput, ExpertObservationsAreNormalisedLikeTheAgents) {
  const config::RunConfig cfg = SmallConfig("ppo { minibatches: 1 } gail { epochs: 1 }");
  const int n = 8;
  const DiscriminatorData b(cfg, n, -0.5f, 4.0, 6.0);
  Rng init(11), rng(12);
  GailDiscriminator disc(cfg, b.obs_dim, b.alloc_dim, init);
  disc.Train(b.obs, b.obs_n, b.flight, b.alloc, b.expert, b.norm, rng);
  const Eigen::MatrixXf& pairs = disc.last_minibatch();
  ASSERT_EQ(pairs.cols(), 2 * n);
  for (int i = 0; i < n; ++i) {
    bool found = false;
    for (int j = 0; j < n && !found; ++j) {
      found = true;
      for (int d = 0; d < b.obs_dim; ++d) {
        const double x = b.obs(d, j);
        const double expected = (x - b.norm.mean()[d]) / std::sqrt(b.norm.Variance(d) + 1e-8);
        if (std::abs(pairs(d, i) - expected) > 1e-4) found = false;
      }
    }
    EXPECT_TRUE(found) << "expert column " << i << " row 0: " << pairs(0, i);
  }
}

// gail.mask_unused_alloc zeroes each pair's unused allocation components by that pair's own
// connected flags: agent pairs whose observations connect all S = 4 SDs keep the four slots and
// lose only the idle component; expert pairs that connect none lose all five.
TEST(GailDiscriminatorInput, EachSideIsMaskedByItsOwnConnectedFlags) {
  const config::RunConfig cfg =
      SmallConfig("ppo { minibatches: 1 } gail { epochs: 1 mask_unused_alloc: true }");
  const sim::SimParams p = config::ToSimParams(cfg);
  ASSERT_EQ(p.max_served, 4);
  ASSERT_GE(p.observed_sds, p.max_served);
  const int n = 8, s = p.max_served;
  DiscriminatorData b(cfg, n, -0.5f);
  // Agent observations: every observed SD connected; the expert's (refilled): none.
  Eigen::MatrixXf agent_raw = b.obs, expert_raw = b.obs;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < p.observed_sds; ++k) {
      agent_raw(3 + 7 * k + 5, i) = 1.0f;
      expert_raw(3 + 7 * k + 5, i) = 0.0f;
    }
  }
  b.expert = ExpertBuffer(b.obs_dim, b.alloc_dim, n);
  b.AddExpertPairs(expert_raw);
  Rng init(11), rng(12);
  GailDiscriminator disc(cfg, b.obs_dim, b.alloc_dim, init);
  disc.Train(agent_raw, b.obs_n, b.flight, b.alloc, b.expert, b.norm, rng);
  const Eigen::MatrixXf& pairs = disc.last_minibatch();
  ASSERT_EQ(pairs.cols(), 2 * n);
  const int a0 = b.obs_dim + kFlightDim;
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c <= s; ++c) {
      EXPECT_EQ(pairs(a0 + c, i), 0.0f) << "expert pair " << i << " component " << c;
      EXPECT_EQ(pairs(a0 + c, n + i), c < s ? 1.0f / (s + 1) : 0.0f)
          << "agent pair " << i << " component " << c;
    }
  }
}

std::vector<float> Params(const checkpoint::Checkpoint& c, int a, const std::string& name) {
  for (const auto& n : c.agents(a).networks()) {
    if (n.name() == name) return {n.params().begin(), n.params().end()};
  }
  ADD_FAILURE() << "no network " << name;
  return {};
}

// DDPG's and MADDPG's target networks start as exact copies of their online networks
// (Lillicrap et al. 2016).
TEST(OffPolicyTargets, StartAsCopiesOfTheOnlineNetworks) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    const LearnerCore core(WithAlgorithm(SmallConfig(), algo));
    const checkpoint::Checkpoint c = core.ToCheckpoint();
    for (int a = 0; a < c.agents_size(); ++a) {
      for (const std::string name : {"flight", "alloc", "critic"}) {
        const std::vector<float> online = Params(c, a, name);
        ASSERT_FALSE(online.empty());
        EXPECT_EQ(Params(c, a, "target_" + name), online) << algo << " agent " << a << " " << name;
      }
    }
  }
}

// The off-policy learners clip their gradients at ddpg.max_grad_norm, not at PPO's
// network.max_grad_norm. Clipping scales a gradient, which Adam's first step hides unless its
// epsilon is far above the gradient (1e3, lr 1: the step is about g / 1e3). A network clip of
// 1e-9 must then leave both networks as they were at 0.5, and a ddpg clip of 1e-9 must not.
TEST(OffPolicyClip, ActorAndCriticClipAtDdpgMaxGradNorm) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    auto train = [&](double network_clip, double ddpg_clip) {
      config::RunConfig cfg = WithAlgorithm(
          SmallConfig("network { adam_epsilon: 1e3 } exploration { warmup_transitions: 0 } "
                      "ddpg { minibatch: 8 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 "
                      "actor_learning_rate: 1 critic_learning_rate: 1 }"),
          algo);
      cfg.mutable_network()->set_max_grad_norm(network_clip);
      cfg.mutable_ddpg()->set_max_grad_norm(ddpg_clip);
      LearnerCore core(cfg);
      EXPECT_FALSE(testing::Round(core, 0).empty()) << algo;
      return core.ToCheckpoint();
    };
    const checkpoint::Checkpoint base = train(0.5, 10), tight_network = train(1e-9, 10),
                                 tight_ddpg = train(0.5, 1e-9);
    for (const char* name : {"critic", "flight", "alloc"}) {
      EXPECT_EQ(Params(tight_network, 0, name), Params(base, 0, name)) << algo << " " << name;
      EXPECT_NE(Params(tight_ddpg, 0, name), Params(base, 0, name)) << algo << " " << name;
    }
  }
}

// A trajectory's columns are slot-major (slot s of replica r at s R + r); the replay takes them
// episode by episode, slot by slot, so that each transition's o' is the next entry. SmallConfig:
// 2 replicas x 6 slots, entry r 6 + s. The warm-up (10,000 transitions) keeps the learners from
// stepping; the replay is read back from the checkpoint.
TEST(OffPolicyReplay, EachEpisodeIsAppendedSlotBySlot) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    LearnerCore core(WithAlgorithm(SmallConfig(), algo));
    const std::vector<Trajectory> batch = Rollout(core, 0);
    for (const Trajectory& t : batch) ASSERT_EQ(core.AddTrajectory(t), "");
    ASSERT_EQ(core.UpdateReady().size(), 4u);
    const checkpoint::Checkpoint c = core.ToCheckpoint();
    const int od = core.obs_dim(), ad = kFlightDim + core.alloc_dim(), replicas = 2, slots = 6;
    const bool joint = std::string(algo) == "maddpg";
    ASSERT_EQ(c.algorithm_state().replays_size(), joint ? 1 : 4) << algo;
    for (int u = 0; u < 4; ++u) {
      const Trajectory& t = batch[u];
      const checkpoint::ReplayState& rep = c.algorithm_state().replays(joint ? 0 : u);
      ASSERT_EQ(rep.size(), replicas * slots) << algo;
      // MADDPG's entry stacks the UAVs: observation u at u od, action u at u ad, reward u at u.
      const int ow = joint ? 4 * od : od, aw = joint ? 4 * ad : ad, rw = joint ? 4 : 1;
      const int o0 = joint ? u * od : 0, a0 = joint ? u * ad : 0, r0 = joint ? u : 0;
      for (int r = 0; r < replicas; ++r) {
        for (int s = 0; s < slots; ++s) {
          const int k = r * slots + s, col = s * replicas + r;
          for (int i = 0; i < od; ++i) {
            ASSERT_EQ(rep.obs(k * ow + o0 + i), t.obs[col * od + i])
                << algo << " UAV " << u << " replica " << r << " slot " << s;
          }
          EXPECT_EQ(rep.action(k * aw + a0), t.flight[col * kFlightDim]) << algo;
          EXPECT_EQ(rep.action(k * aw + a0 + kFlightDim), t.alloc[col * t.alloc_dim]) << algo;
          EXPECT_EQ(rep.reward(k * rw + r0), t.reward[col]) << algo;
          EXPECT_EQ(rep.done()[k], s == slots - 1 ? 1 : 0) << algo;
        }
      }
    }
  }
}

// The critic's target bootstraps from o', the observation of the entry after j in the replay,
// and from o itself only where it is masked out (j ends its episode). One gradient step of 8
// draws, each read back with the raw o' it used.
TEST(OffPolicyTargets, BootstrapFromTheNextObservation) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    LearnerCore core(WithAlgorithm(
        SmallConfig("exploration { warmup_transitions: 0 } "
                    "ddpg { minibatch: 8 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 }"),
        algo));
    const std::vector<UpdateStats> stats = testing::Round(core, 0);
    ASSERT_FALSE(stats.empty()) << algo;
    ASSERT_EQ(stats[0].Get("gradient_steps"), 1) << algo;
    const checkpoint::Checkpoint c = core.ToCheckpoint();
    const bool joint = std::string(algo) == "maddpg";
    const int od = core.obs_dim(), ow = joint ? 4 * od : od;
    for (int u = 0; u < 4; ++u) {
      const checkpoint::ReplayState& rep = c.algorithm_state().replays(joint ? 0 : u);
      std::vector<std::int64_t> idx;
      Eigen::MatrixXf next;
      if (joint) {
        const auto& m = dynamic_cast<const Maddpg&>(core.algorithm());
        idx = m.last_indices();
        next = m.last_next_observations(u);
      } else {
        const auto& d = dynamic_cast<const Ddpg&>(core.algorithm());
        idx = d.last_indices(u);
        next = d.last_next_observations(u);
      }
      ASSERT_EQ(idx.size(), 8u);
      ASSERT_EQ(next.cols(), 8);
      int bootstrapped = 0;
      for (int i = 0; i < 8; ++i) {
        const std::int64_t j = idx[i];
        const bool done = rep.done()[j] != 0;
        bootstrapped += done ? 0 : 1;
        const std::int64_t k = done ? j : j + 1;
        for (int d = 0; d < od; ++d) {
          ASSERT_EQ(next(d, i), rep.obs(k * ow + (joint ? u * od : 0) + d))
              << algo << " UAV " << u << " draw " << i << " entry " << j;
        }
      }
      EXPECT_GT(bootstrapped, 0) << algo;
    }
  }
}

// MADDPG's critics read every UAV's observation through that UAV's own normaliser, as its actor
// does: rows u od .. (u + 1) od of the joint input of a step hold o_u of each draw normalised by
// UAV u's statistics. The scenario's observations are far from zero mean and unit variance, so
// the raw ones differ.
TEST(MaddpgUpdate, TheCriticsReadEachUavsObservationNormalised) {
  LearnerCore core(
      WithAlgorithm(SmallConfig("exploration { warmup_transitions: 0 } "
                                "ddpg { maddpg_minibatch: 8 gradient_steps_ratio: 0.05 }"),
                    "maddpg"));
  const std::vector<UpdateStats> stats = testing::Round(core, 0);
  ASSERT_FALSE(stats.empty());
  ASSERT_EQ(stats[0].Get("gradient_steps"), 1);
  const checkpoint::Checkpoint c = core.ToCheckpoint();
  const auto& m = dynamic_cast<const Maddpg&>(core.algorithm());
  const Eigen::MatrixXf& x = m.last_joint_input();
  const checkpoint::ReplayState& rep = c.algorithm_state().replays(0);
  const int od = core.obs_dim(), n = 4;
  ASSERT_EQ(x.cols(), 8);
  double raw_gap = 0;
  for (int u = 0; u < n; ++u) {
    nn::RunningMeanStd norm(od);
    LoadStats(c.agents(u).obs_stats(), &norm, "UAV normaliser");
    Eigen::MatrixXf raw(od, 8), want;
    for (int i = 0; i < 8; ++i) {
      for (int d = 0; d < od; ++d) raw(d, i) = rep.obs(m.last_indices()[i] * n * od + u * od + d);
    }
    norm.Normalize(raw, &want);
    for (int i = 0; i < 8; ++i) {
      for (int d = 0; d < od; ++d) {
        ASSERT_FLOAT_EQ(x(u * od + d, i), want(d, i)) << "UAV " << u << " draw " << i << " " << d;
        raw_gap = std::max(raw_gap, static_cast<double>(std::abs(raw(d, i) - want(d, i))));
      }
    }
  }
  EXPECT_GT(raw_gap, 0.1);
}

// An off-policy algorithm that joins worlds (MADDPG) takes data of any age, but in async mode a
// trajectory waits for the rest of its world at most 8 versions (kMaxWorldWaitVersions): a lone
// version-0 trajectory is kept while its agent is at version 8 and counted as an incomplete world
// at version 9. No gradient step is taken (the replay is below exploration.warmup_transitions).
TEST(AsyncTrajectories, MaddpgDropsAWorldThatWaitedPastEightVersions) {
  LearnerCore core(WithAlgorithm(SmallConfig("run { sync: false }"), "maddpg"));
  const Trajectory lone = Rollout(core, 50)[2];
  ASSERT_EQ(core.AddTrajectory(lone), "");
  for (int v = 0; v < 9; ++v) ASSERT_EQ(testing::Round(core, v).size(), 4u) << v;
  ASSERT_EQ(core.version(2), 9);
  EXPECT_EQ(core.drops().count("incomplete_world"), 0u);  // the sweep before round 9 saw lag 8
  ASSERT_EQ(testing::Round(core, 9).size(), 4u);
  EXPECT_EQ(core.drops().at("incomplete_world"), 1);
}

// MADDPG's actor a ascends its own critic through UAV a's action rows of the joint input
// (x = [o_0 .. o_3, a_0 .. a_3]). With critic 1's first-layer columns for a_1 zeroed, a critic
// rate of 1e-30 (the step cannot bring them back in float) and no pre-activation penalty, dQ_1/da_1
// is 0, so agent 1's actor takes no step; with the columns kept it moves.
TEST(MaddpgUpdate, EachActorAscendsItsCriticThroughItsOwnActionRows) {
  auto actor_change = [](bool zero_own_rows) {
    const config::RunConfig cfg = WithAlgorithm(
        SmallConfig("exploration { warmup_transitions: 0 } "
                    "ddpg { minibatch: 1000 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 "
                    "critic_learning_rate: 1e-30 maddpg_preactivation_l2: 0 }"),
        "maddpg");
    LearnerCore core(cfg);
    checkpoint::Checkpoint c = core.ToCheckpoint();
    const int n = 4, od = core.obs_dim(), ad = kFlightDim + core.alloc_dim();
    for (auto& net : *c.mutable_agents(1)->mutable_networks()) {
      if (net.name() != "critic" || !zero_own_rows) continue;
      nn::Mlp<float> mlp(std::vector<int>(net.layer_sizes().begin(), net.layer_sizes().end()));
      std::copy(net.params().begin(), net.params().end(), mlp.params().begin());
      for (int j = n * od + ad; j < n * od + 2 * ad; ++j) mlp.weight(0).col(j).setZero();
      for (int i = 0; i < net.params_size(); ++i) net.set_params(i, mlp.params()[i]);
    }
    core.Restore(c);
    const checkpoint::Checkpoint before = core.ToCheckpoint();
    const std::vector<UpdateStats> stats = testing::Round(core, 0);
    EXPECT_FALSE(stats.empty());
    EXPECT_EQ(stats[0].Get("gradient_steps"), 1);
    const checkpoint::Checkpoint after = core.ToCheckpoint();
    double most = 0;
    for (const char* name : {"flight", "alloc"}) {
      const std::vector<float> a = Params(before, 1, name), b = Params(after, 1, name);
      for (std::size_t i = 0; i < a.size(); ++i)
        most = std::max(most, std::abs(double(b[i]) - a[i]));
    }
    return most;
  };
  EXPECT_LT(actor_change(true), 1e-12);
  EXPECT_GT(actor_change(false), 1e-6);
}

// A restore starts the learner from the checkpoint alone: trajectories pending before it are
// gone, so a batch needs every sender again.
TEST(LearnerCoreRestore, DropsThePendingTrajectories) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig(), "ppo");
  LearnerCore core(cfg);
  const checkpoint::Checkpoint start = core.ToCheckpoint();
  std::vector<Trajectory> batch = Rollout(core, 0);
  for (int u = 0; u < 3; ++u) ASSERT_EQ(core.AddTrajectory(batch[u]), "");
  ASSERT_EQ(core.MissingSenders().size(), 1u);
  core.Restore(start);
  EXPECT_EQ(core.MissingSenders().size(), 4u);
  ASSERT_EQ(core.AddTrajectory(batch[3]), "");
  EXPECT_TRUE(core.UpdateReady().empty());
  for (int u = 0; u < 3; ++u) EXPECT_EQ(core.AddTrajectory(batch[u]), "");  // no duplicate
  EXPECT_EQ(core.UpdateReady().size(), 4u);
}

// The target actor acts as the online one does, tanh on the flight head and softmax on the
// allocation head; copies of the online heads, its actions are tanh and softmax of their outputs.
TEST(OffPolicyTargets, TheTargetActorSquashesItsFlightAndSoftmaxesItsAllocation) {
  const config::RunConfig cfg = SmallConfig();
  const sim::SimParams p = config::ToSimParams(cfg);
  const int od = p.ObsDim(), k = p.AllocDim();
  DeterministicLearner learner(cfg, od, k, od + kFlightDim + k, 5);
  // Output biases of +-2.5 put the flight pre-activations well past tanh's linear range; the
  // targets, copied before, are copied again.
  nn::Mlp<float>& flight = learner.actor().flight();
  flight.bias(flight.num_layers() - 1)(0) = 2.5f;
  flight.bias(flight.num_layers() - 1)(1) = -2.5f;
  learner.Polyak(1.0);
  Eigen::MatrixXf x(od, 6);
  for (int i = 0; i < 6; ++i) x.col(i).setConstant(i % 2 ? 3.0f : -3.0f);
  Eigen::MatrixXf action;
  learner.ActTarget(x, &action);
  ASSERT_EQ(action.rows(), kFlightDim + k);
  const Eigen::MatrixXf pre = learner.actor().flight().Forward(x);
  const Eigen::MatrixXf z = learner.actor().alloc().Forward(x);
  ASSERT_GT(pre.cwiseAbs().maxCoeff(), 1.5f);
  for (int i = 0; i < 6; ++i) {
    for (int d = 0; d < kFlightDim; ++d) {
      EXPECT_NEAR(action(d, i), std::tanh(pre(d, i)), 1e-6) << i;
    }
    const Eigen::VectorXf e = (z.col(i).array() - z.col(i).maxCoeff()).exp().matrix();
    for (int c = 0; c < k; ++c) EXPECT_NEAR(action(kFlightDim + c, i), e[c] / e.sum(), 1e-6);
  }
}

// The learners take their first gradient step once the replay holds
// exploration.warmup_transitions (and a minibatch): a round of SmallConfig brings 12 transitions
// per agent (MADDPG: 12 joint ones), so a warm-up of 12 steps in that round and one of 13 does not.
TEST(OffPolicyWarmup, TheFirstStepComesWhenTheReplayHoldsTheWarmup) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    for (const int warmup : {12, 13}) {
      config::RunConfig cfg = WithAlgorithm(
          SmallConfig("ddpg { minibatch: 8 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 }"),
          algo);
      cfg.mutable_exploration()->set_warmup_transitions(warmup);
      LearnerCore core(cfg);
      const std::vector<UpdateStats> stats = testing::Round(core, 0);
      ASSERT_FALSE(stats.empty()) << algo;
      EXPECT_EQ(stats[0].Get("gradient_steps"), warmup == 12 ? 1 : 0) << algo << " " << warmup;
    }
  }
}

// The exploration schedule counts a version's episodes over every group: 2 groups x 2 replicas
// x 6 slots = 24 transitions a UAV a version, so a warm-up of 100 plays uniform actions through
// version 4 (96) and not at 5 (120); a decay over 40 world episodes is half way at version 5
// (20 episodes).
TEST(OffPolicy, ExplorationScheduleCountsEveryGroup) {
  const config::RunConfig cfg = SmallConfig(
      "run { groups: 2 } exploration { warmup_transitions: 100 sigma_decay_episodes: 40 "
      "final_sigma_fraction: 0 flight_sigma: 0.2 alloc_logit_sigma: 0.4 }");
  EXPECT_TRUE(ExplorationAt(cfg, 4).uniform);
  EXPECT_FALSE(ExplorationAt(cfg, 5).uniform);
  EXPECT_DOUBLE_EQ(ExplorationAt(cfg, 5).flight_sigma, 0.1);
  EXPECT_DOUBLE_EQ(ExplorationAt(cfg, 5).alloc_logit_sigma, 0.2);
}

// Each head explores with its own noise: flight noise alone leaves the allocation at the noiseless
// softmax, allocation-logit noise alone leaves the flight at the noiseless tanh, and each moves
// its own head.
TEST(OffPolicy, EachHeadExploresWithItsOwnSigma) {
  const int od = 4, k = 3, b = 6;
  Actor actor(od, k, 8, 2, ActorKind::kDeterministic);
  Rng init(5);
  actor.Init(init, 0.0);
  const Eigen::MatrixXf obs = Eigen::MatrixXf::Random(od, b);
  Eigen::MatrixXf flight0(2, b), alloc0(k, b), flight(2, b), alloc(k, b);
  actor.Act(obs.data(), b, nullptr, flight0.data(), alloc0.data(), nullptr, nullptr);
  Rng rng(7);
  actor.set_exploration({0.3, 0.0, false});
  actor.Act(obs.data(), b, &rng, flight.data(), alloc.data(), nullptr, nullptr);
  EXPECT_FALSE(flight.isApprox(flight0, 1e-3f));
  EXPECT_TRUE(alloc.isApprox(alloc0, 1e-6f));
  actor.set_exploration({0.0, 0.3, false});
  actor.Act(obs.data(), b, &rng, flight.data(), alloc.data(), nullptr, nullptr);
  EXPECT_TRUE(flight.isApprox(flight0, 1e-6f));
  EXPECT_FALSE(alloc.isApprox(alloc0, 1e-3f));
}

// A trajectory's episode figures are each replica's own: the extrinsic return of replica r is
// the sum of its slots' rewards (columns s R + r).
TEST(TrajectoryRecorder, EachReplicaKeepsItsOwnEpisodeFigures) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  for (const Trajectory& t : Rollout(core, 0)) {
    ASSERT_EQ(t.replicas, 2);
    double sums[2] = {0, 0};
    for (int s = 0; s < t.slots; ++s) {
      for (int r = 0; r < 2; ++r) sums[r] += t.reward[s * 2 + r];
    }
    ASSERT_NE(sums[0], sums[1]);
    for (int r = 0; r < 2; ++r) {
      EXPECT_NEAR(t.episode[r * kNumEpisodeFields + kExtrinsicReturn], sums[r],
                  1e-4 * (1 + std::abs(sums[r])))
          << "UAV " << t.uav << " replica " << r;
    }
  }
}

// A trajectory's episode figures each come from their own field of the episode's statistics.
TEST(TrajectoryRecorder, EachEpisodeFigureFromItsOwnStatistic) {
  sim::EpisodeStats s;
  s.offloads = 41;
  s.violations = 3;
  s.fairness_total = 17.5;
  s.delay_total = 2.25;
  s.e_move = 9000;
  s.e_comp = 120;
  s.extrinsic_return = -6.5;
  float out[kNumEpisodeFields];
  CopyEpisodeStats(s, out);
  EXPECT_EQ(out[kOffloads], 41);
  EXPECT_EQ(out[kViolations], 3);
  EXPECT_EQ(out[kFairnessTotal], 17.5f);
  EXPECT_EQ(out[kDelayTotal], 2.25f);
  EXPECT_EQ(out[kEnergyMove], 9000);
  EXPECT_EQ(out[kEnergyComp], 120);
  EXPECT_EQ(out[kExtrinsicReturn], -6.5f);
}

// A recorder is reused batch after batch: Begin stamps the new batch's identity and starts its
// fallback count from 0, so a batch with no fallback slot reports none whatever came before.
TEST(TrajectoryRecorder, EachBatchStartsWithItsOwnIdentityAndNoFallbackSlots) {
  TrajectoryRecorder rec(2, 3, 4, 5, 6);
  rec.Begin(1, 30, 7, 11);
  rec.trajectory().fallback_slots = 3;
  Trajectory first = std::move(rec.trajectory());
  EXPECT_EQ(first.fallback_slots, 3);
  rec.Begin(0, 42, 8, 12);
  const Trajectory& t = rec.trajectory();
  EXPECT_EQ(t.fallback_slots, 0);
  EXPECT_EQ(t.uav, 2);
  EXPECT_EQ(t.group, 0);
  EXPECT_EQ(t.first_episode, 42);
  EXPECT_EQ(t.policy_version, 8);
  EXPECT_EQ(t.fragment_seq, 12u);
  EXPECT_TRUE(t.MisSizedField().empty()) << t.MisSizedField();
  EXPECT_EQ(t.obs.size(), 3u * 4 * 5);
}

// A shared DPPOIL agent learns from every UAV, so its expert buffer holds
// gail.expert_buffer_episodes x slots x N pairs: 2 x 6 x 4 = 48.
TEST(LearnerCoreExpert, ASharedAgentsBufferHoldsEveryUavsShare) {
  const LearnerCore core(WithAlgorithm(
      SmallConfig("network { share_parameters: true } gail { expert_buffer_episodes: 2 }"),
      "dppoil"));
  EXPECT_EQ(core.expert_fill().capacity, 48);
}

// The round's lag figures are per trajectory, not per agent: one shared agent takes the four
// UAVs' trajectories, two played with the version before (lag 1) and two with the current one.
TEST(RoundCounters, PolicyLagMeanIsOverTheTrajectoriesOfASharedAgent) {
  LearnerCore core(
      WithAlgorithm(SmallConfig("run { sync: false } network { share_parameters: true }"), "ppo"));
  ASSERT_FALSE(testing::Round(core, 0).empty());
  auto batch = Rollout(core, 1);
  batch[1].policy_version = 0;
  batch[3].policy_version = 0;
  for (auto& t : batch) ASSERT_EQ(core.AddTrajectory(std::move(t)), "");
  ASSERT_EQ(core.UpdateReady().size(), 1u);
  EXPECT_DOUBLE_EQ(core.last_policy_lag_mean(), 0.5);
  EXPECT_EQ(core.last_policy_lag_max(), 1);
}

// env_steps counts UAV-steps: a round of 4 UAVs x 2 replicas x 6 slots is 48, and 2 world
// episodes.
TEST(RoundCounters, EnvStepsCountEveryReplicasSlotOfEveryUav) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  ASSERT_FALSE(testing::Round(core, 0).empty());
  EXPECT_EQ(core.env_steps(), 48);
  EXPECT_EQ(core.episodes(), 2);
  ASSERT_FALSE(testing::Round(core, 1).empty());
  EXPECT_EQ(core.env_steps(), 96);
}

// An async run's agents move at their own pace; its checkpoint holds each agent's version, and a
// resume continues each from its own (not all from the slowest).
TEST(AsyncCheckpoint, EachAgentResumesAtItsOwnVersion) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig("run { sync: false }"), "ppo");
  LearnerCore core(cfg);
  for (int round = 0; round < 2; ++round) {
    ASSERT_EQ(core.AddTrajectory(Rollout(core, round)[2]), "");
    ASSERT_EQ(core.UpdateReady().size(), 1u);
  }
  ASSERT_EQ(core.version(2), 2);
  ASSERT_EQ(core.version(0), 0);
  LearnerCore resumed(cfg);
  resumed.Restore(core.ToCheckpoint());
  for (int u = 0; u < 4; ++u) EXPECT_EQ(resumed.version(u), u == 2 ? 2 : 0) << "UAV " << u;
  EXPECT_EQ(resumed.Weights(2).version, 2);
}

// Async takes an agent's oldest data first, by the version it was played with, whatever its
// group: with two groups (two trajectories a round), UAV 0 at version 2 holding group 0's
// batches 2 and 3 (played at 2) and group 1's batch 2 (played at 1) takes group 1's and one of
// group 0's, lags 1 and 0.
TEST(AsyncTrajectories, TheOldestPolicyVersionGoesFirstAcrossGroups) {
  LearnerCore core(WithAlgorithm(SmallConfig("run { sync: false groups: 2 }"), "ppo"));
  for (int round = 0; round < 2; ++round) {
    for (int g = 0; g < 2; ++g) ASSERT_EQ(core.AddTrajectory(Rollout(core, round, g)[0]), "");
    ASSERT_EQ(core.UpdateReady().size(), 1u);
  }
  ASSERT_EQ(core.version(0), 2);
  ASSERT_EQ(core.AddTrajectory(Rollout(core, 2, 0)[0]), "");
  ASSERT_EQ(core.AddTrajectory(Rollout(core, 3, 0)[0]), "");
  Trajectory older = Rollout(core, 2, 1)[0];
  older.policy_version = 1;
  ASSERT_EQ(core.AddTrajectory(older), "");
  ASSERT_EQ(core.UpdateReady().size(), 1u);
  EXPECT_DOUBLE_EQ(core.last_policy_lag_mean(), 0.5);
  EXPECT_EQ(core.last_policy_lag_max(), 1);
}

// MAPPO's agents scale their returns as PPO's do (ppo.scale_returns): after one round each
// agent's return statistics hold one value a slot per episode, 6 x 2 = 12.
TEST(MappoUpdate, EachAgentScalesItsReturns) {
  LearnerCore core(WithAlgorithm(SmallConfig("ppo { scale_returns: true }"), "mappo"));
  ASSERT_FALSE(testing::Round(core, 0).empty());
  const checkpoint::Checkpoint c = core.ToCheckpoint();
  for (int a = 0; a < 4; ++a) EXPECT_EQ(c.agents(a).return_stats().count(), 12) << "agent " << a;
}

std::vector<float> AlgorithmParams(const checkpoint::Checkpoint& c, const std::string& name) {
  for (const auto& n : c.algorithm_state().networks()) {
    if (n.name() == name) return {n.params().begin(), n.params().end()};
  }
  ADD_FAILURE() << "no algorithm network " << name;
  return {};
}

// MAPPO's central critic clips at network.max_grad_norm, as PPO's critics do, not at the
// off-policy learners' ddpg.max_grad_norm (the device of OffPolicyClip: Adam's epsilon 1e3 makes
// the step about g / 1e3, so a clip shows).
TEST(MappoUpdate, TheCentralCriticClipsAtNetworkMaxGradNorm) {
  auto train = [](double network_clip, double ddpg_clip) {
    config::RunConfig cfg = WithAlgorithm(
        SmallConfig("network { adam_epsilon: 1e3 learning_rate: 1 } ppo { epochs: 1 }"), "mappo");
    cfg.mutable_network()->set_max_grad_norm(network_clip);
    cfg.mutable_ddpg()->set_max_grad_norm(ddpg_clip);
    LearnerCore core(cfg);
    EXPECT_FALSE(testing::Round(core, 0).empty());
    return AlgorithmParams(core.ToCheckpoint(), "central_critic");
  };
  const std::vector<float> base = train(0.5, 10);
  EXPECT_NE(train(1e-9, 10), base);
  EXPECT_EQ(train(0.5, 1e-9), base);
}

// A learner started before its expert generator is plain PPO only until the first expert pairs
// arrive: with one episode's pairs of a 64-episode buffer the discriminator trains and alpha
// (1 at the start of the linear decay) shapes the reward.
TEST(DppoilExpert, APartlyFilledBufferAlreadyTrainsTheDiscriminator) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "dppoil"));
  const sim::SimParams p = config::ToSimParams(core.config());
  for (const auto& s : CollectExpertSamples(p, sim::Layout::Generate(p), 1, 99, 0, 1)) {
    ASSERT_EQ(core.AddExpertSamples(s), "");
  }
  ASSERT_EQ(core.expert_fill().samples, 4 * 6);
  const std::vector<UpdateStats> stats = testing::Round(core, 0);
  ASSERT_EQ(stats.size(), 4u);
  for (const UpdateStats& s : stats) {
    EXPECT_DOUBLE_EQ(s.Get("alpha"), 1.0);
    EXPECT_NE(s.Get("intrinsic_reward"), 0.0);
    EXPECT_GT(s.Get("disc_loss"), 0.0);
  }
}

std::vector<int> LayerSizesOf(const checkpoint::Checkpoint& c, const std::string& name) {
  for (const auto& n : c.agents(0).networks()) {
    if (n.name() == name) return {n.layer_sizes().begin(), n.layer_sizes().end()};
  }
  for (const auto& n : c.algorithm_state().networks()) {
    if (n.name() == name) return {n.layer_sizes().begin(), n.layer_sizes().end()};
  }
  ADD_FAILURE() << "no network " << name;
  return {};
}

// Each network takes its width from its own setting: the policies and PPO's critics
// network.hidden (8), the off-policy critics ddpg.hidden (12), MAPPO's central critic
// mappo.critic_hidden (10); network.layers (2) for all.
TEST(NetworkWidths, EachNetworkFromItsOwnSetting) {
  const std::string widths =
      "network { hidden: 8 layers: 2 } ddpg { hidden: 12 } mappo { critic_hidden: 10 }";
  for (const char* algo : {"ppo", "mappo", "ddpg", "maddpg"}) {
    SCOPED_TRACE(algo);
    const LearnerCore core(WithAlgorithm(SmallConfig(widths), algo));
    const checkpoint::Checkpoint c = core.ToCheckpoint();
    const int od = core.obs_dim(), ad = core.alloc_dim();
    EXPECT_EQ(LayerSizesOf(c, "flight"), (std::vector<int>{od, 8, 8, 2}));
    EXPECT_EQ(LayerSizesOf(c, "alloc"), (std::vector<int>{od, 8, 8, ad}));
    const std::string a = algo;
    if (a == "ppo") {
      EXPECT_EQ(LayerSizesOf(c, "critic"), (std::vector<int>{od, 8, 8, 1}));
    }
    if (a == "mappo") {
      EXPECT_EQ(LayerSizesOf(c, "central_critic"), (std::vector<int>{4 * od, 10, 10, 4}));
    }
    if (a == "ddpg") {
      EXPECT_EQ(LayerSizesOf(c, "critic"), (std::vector<int>{od + 2 + ad, 12, 12, 1}));
    }
    if (a == "maddpg") {
      EXPECT_EQ(LayerSizesOf(c, "critic"), (std::vector<int>{4 * (od + 2 + ad), 12, 12, 1}));
    }
  }
}

// How far one round moves agent 0's network `name` at network.max_grad_norm `clip`, with Adam's
// epsilon 1e3 and lr 1: the step is then about g / 1e3, so a clip shows in it.
float LargestMoveAtClip(const char* algo, const std::string& extra, const std::string& name,
                        double clip) {
  config::RunConfig cfg =
      WithAlgorithm(SmallConfig("network { adam_epsilon: 1e3 learning_rate: 1 } " + extra), algo);
  cfg.mutable_network()->set_max_grad_norm(clip);
  LearnerCore core(cfg);
  if (std::string(algo) == "dppoil") testing::FillExpert(core);
  const std::vector<float> before = Params(core.ToCheckpoint(), 0, name);
  EXPECT_FALSE(testing::Round(core, 0).empty());
  const std::vector<float> after = Params(core.ToCheckpoint(), 0, name);
  float most = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    most = std::max(most, std::abs(after[i] - before[i]));
  }
  return most;
}

// The discriminator clips its gradient at network.max_grad_norm: at 1e-9 its weights stay where
// they started, at 0.5 they move. skip_accuracy 1 keeps D training whatever its accuracy.
TEST(GailDiscriminatorClip, TheDiscriminatorClipsAtNetworkMaxGradNorm) {
  const std::string extra = "gail { skip_accuracy: 1 }";
  EXPECT_LT(LargestMoveAtClip("dppoil", extra, "discriminator", 1e-9), 1e-7f);
  EXPECT_GT(LargestMoveAtClip("dppoil", extra, "discriminator", 0.5), 1e-5f);
}

// The critic learns what it is shown: the same batch update after update, with lambda 1 (the
// returns are the discounted rewards, whatever the values), leaves PPO's critic and MAPPO's
// central critic explaining nearly all of the returns' variance (above 0.999 here, 0.9 asked). A
// minibatch whose targets are not its own samples' returns, or a critic trained on other inputs
// than those it is evaluated on, stays near 0.
constexpr char kCriticFit[] =
    "network { learning_rate: 0.003 } ppo { gae_lambda: 1 scale_returns: false gamma: 0.5 }";

TEST(CriticFit, PpoCriticFitsTheReturnsOfABatchItSeesAgain) {
  const config::RunConfig cfg = SmallConfig(kCriticFit);
  LearnerCore core(WithAlgorithm(cfg, "ppo"));
  const Trajectory t = Rollout(core, 0)[0];
  PpoAgent agent = MakeAgent(cfg);
  double ev = 0;
  for (int update = 0; update < 40; ++update) {
    PpoStats stats;
    agent.BeginUpdate({&t}, &stats);
    for (int c = 0; c < agent.columns(); ++c) agent.reward()[c] = static_cast<float>(c % 5) * 0.3f;
    agent.EstimateValues();
    agent.ComputeAdvantages(&stats);
    agent.Epochs(&stats);
    agent.EndUpdate();
    ev = stats.explained_variance;
  }
  EXPECT_GT(ev, 0.9);
}

TEST(CriticFit, MappoCentralCriticFitsTheReturnsOfARoundItSeesAgain) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig(kCriticFit), "mappo");
  LearnerCore core(cfg);
  std::vector<Trajectory> batch = Rollout(core, 0);
  for (Trajectory& t : batch) {
    for (std::size_t c = 0; c < t.reward.size(); ++c) {
      t.reward[c] = static_cast<float>((c + t.uav) % 5) * 0.3f;
    }
  }
  const std::unique_ptr<Algorithm> mappo = MakeAlgorithm(cfg, AgentLayout::FromConfig(cfg));
  Round round;
  for (int u = 0; u < 4; ++u) round.batches.push_back({u, {&batch[u]}});
  round.progress = {0, cfg.run().episodes()};
  const ParallelFor serial = [](int count, const std::function<void(int)>& task) {
    for (int i = 0; i < count; ++i) task(i);
  };
  std::vector<UpdateStats> stats;
  for (int update = 0; update < 40; ++update) stats = mappo->Update(round, serial);
  for (const UpdateStats& s : stats) EXPECT_GT(s.Get("explained_variance"), 0.9);
}

// Writes into t the behaviour log-probs the agent's own policy gives t's actions on obs_n (t's
// observations as the agent sees them), so that an update on t starts at ratio 1.
void StampOwnLogProbs(PpoAgent& agent, const Eigen::MatrixXf& obs_n, Trajectory* t) {
  const int n = t->agent_steps();
  Eigen::RowVectorXf logp;
  nn::DiagGaussian<float>::LogProb(agent.actor().flight().Forward(obs_n), agent.actor().log_std(),
                                   Eigen::Map<const Eigen::MatrixXf>(t->flight.data(), 2, n),
                                   &logp);
  std::copy_n(logp.data(), n, t->logp_flight.data());
  nn::Dirichlet<float>::LogProb(agent.actor().alloc().Forward(obs_n),
                                Eigen::Map<const Eigen::MatrixXf>(t->alloc.data(), t->alloc_dim, n),
                                &logp);
  std::copy_n(logp.data(), n, t->logp_alloc.data());
}

// Each minibatch column keeps its own sample's behaviour log-probs and actions: a second update
// on a batch whose log-probs the agent's own (unmoved: lr 1e-30) policy computed sees a ratio of
// exactly 1 on every sample, so its approx-KL is ~0 and nothing is clipped, over two shuffled
// minibatches and two epochs. The batch's extrinsic reward figure is the mean of its rewards.
TEST(PpoMinibatch, EachColumnKeepsItsOwnBehaviourLogProbsAndActions) {
  const config::RunConfig cfg =
      SmallConfig("network { learning_rate: 1e-30 } ppo { epochs: 2 minibatches: 2 target_kl: 0 }");
  LearnerCore core(WithAlgorithm(cfg, "ppo"));
  Trajectory t = Rollout(core, 0)[0];
  PpoAgent agent = MakeAgent(cfg);
  auto update = [&] {
    PpoStats stats;
    agent.BeginUpdate({&t}, &stats);
    agent.EstimateValues();
    agent.ComputeAdvantages(&stats);
    agent.Epochs(&stats);
    agent.EndUpdate();
    return stats;
  };
  update();  // seeds the observation normaliser; the policy does not move
  const int n = t.agent_steps();
  Eigen::MatrixXf obs_n;
  agent.actor().obs_norm().Normalize(Eigen::Map<const Eigen::MatrixXf>(t.obs.data(), t.obs_dim, n),
                                     &obs_n);
  StampOwnLogProbs(agent, obs_n, &t);
  const PpoStats stats = update();
  EXPECT_LT(stats.approx_kl_flight, 1e-9);
  EXPECT_LT(stats.approx_kl_alloc, 1e-9);
  EXPECT_EQ(stats.clip_fraction_flight, 0.0);
  EXPECT_EQ(stats.clip_fraction_alloc, 0.0);
  double mean = 0;
  for (float r : t.reward) mean += r / n;
  EXPECT_NEAR(stats.extrinsic_reward, mean, 1e-6 * (1 + std::abs(mean)));
}

// Each sample's advantage stays with it through the shuffles: two epochs of one minibatch on a
// batch whose behaviour log-probs are the agent's own (ratio 1 on the first epoch, whose
// surrogate is then -mean(A) = 0 for normalised A), so the second epoch's surrogate is the first
// step's improvement, -mean((r - 1) A) < 0 for both policies. Advantages paired with other
// samples than their own would leave it near 0, of either sign: 96 samples (16 episodes) keep
// that chance correlation small. Here -0.017 (flight) and -0.027 (allocation); -0.008 asked.
TEST(PpoMinibatch, EachSampleKeepsItsOwnAdvantageThroughTheShuffles) {
  const config::RunConfig cfg = SmallConfig(
      "run { replicas: 16 } network { learning_rate: 0.003 } "
      "ppo { epochs: 2 minibatches: 1 target_kl: 0 clip_epsilon: 10 gamma: 0 "
      "scale_returns: false normalize_observations: false }");
  LearnerCore core(WithAlgorithm(cfg, "ppo"));
  Trajectory t = Rollout(core, 0)[0];
  ASSERT_EQ(t.agent_steps(), 96);
  PpoAgent agent = MakeAgent(cfg);
  // normalize_observations is off: the agent sees the raw observations.
  StampOwnLogProbs(agent, Eigen::Map<const Eigen::MatrixXf>(t.obs.data(), t.obs_dim, 96), &t);
  PpoStats stats;
  agent.BeginUpdate({&t}, &stats);
  agent.EstimateValues();
  agent.ComputeAdvantages(&stats);
  agent.Epochs(&stats);
  EXPECT_LT(stats.policy_loss_flight, -0.008);
  EXPECT_LT(stats.policy_loss_alloc, -0.008);
}

// PPO's critic clips at network.max_grad_norm: at 1e-9 it stays where it started.
TEST(PpoCriticClip, TheCriticClipsAtNetworkMaxGradNorm) {
  EXPECT_LT(LargestMoveAtClip("ppo", "ppo { epochs: 1 }", "critic", 1e-9), 1e-7f);
  EXPECT_GT(LargestMoveAtClip("ppo", "ppo { epochs: 1 }", "critic", 0.5), 1e-5f);
}

// MAPPO's central critic takes ppo.epochs x ppo.minibatches Adam steps a round (3 x 2 = 6), and
// every agent's figures carry its gradient norm.
TEST(MappoUpdate, TheCentralCriticStepsEpochsTimesMinibatches) {
  LearnerCore core(
      WithAlgorithm(SmallConfig("ppo { epochs: 3 minibatches: 2 target_kl: 0 }"), "mappo"));
  const std::vector<UpdateStats> stats = testing::Round(core, 0);
  ASSERT_EQ(stats.size(), 4u);
  for (const UpdateStats& s : stats) EXPECT_GT(s.Get("grad_norm_critic"), 0.0);
  const checkpoint::Checkpoint c = core.ToCheckpoint();
  ASSERT_EQ(c.algorithm_state().networks_size(), 1);
  EXPECT_EQ(c.algorithm_state().networks(0).adam().step(), 6);
}

// The discriminator's agent pairs carry the agent's own allocations and its expert pairs the
// expert's flights: the agent allocates (0.7, 0.3, 0, ...) and the expert uniformly; checked on
// a second update, so that the previous update's expert draws cannot stand in for either.
TEST(GailDiscriminatorInput, EachSideCarriesItsOwnActions) {
  const config::RunConfig cfg = SmallConfig("gail { skip_accuracy: 1 }");
  testing::DiscriminatorData data(cfg, 8, 0.25f);
  data.alloc.setZero();
  data.alloc.row(0).setConstant(0.7f);
  data.alloc.row(1).setConstant(0.3f);
  Rng rng(5);
  GailDiscriminator d(cfg, data.obs_dim, data.alloc_dim, rng);
  for (int update = 0; update < 2; ++update) {
    d.Train(data.obs, data.obs_n, data.flight, data.alloc, data.expert, data.norm, rng);
  }
  const Eigen::MatrixXf& pairs = d.last_minibatch();
  const int m = static_cast<int>(pairs.cols()) / 2, od = data.obs_dim, ad = data.alloc_dim;
  for (int i = 0; i < m; ++i) {
    EXPECT_EQ(pairs(od, i), 0.5f) << "expert flight, pair " << i;  // AddExpertPairs' 0.5
    EXPECT_EQ(pairs(od, m + i), 0.25f) << "agent flight, pair " << i;
    EXPECT_NEAR(pairs(od + 2, i), 1.0f / ad, 1e-7f) << "expert allocation, pair " << i;
    EXPECT_EQ(pairs(od + 2, m + i), 0.7f) << "agent allocation, pair " << i;
    EXPECT_EQ(pairs(od + 3, m + i), 0.3f) << "agent allocation, pair " << i;
  }
}

// Without intrinsic_fraction the intrinsic reward enters scaled by alpha: alpha 0.5 adds half
// of what alpha 1 adds, sample by sample.
TEST(GailIntrinsicReward, AlphaScalesWhatIsAdded) {
  const config::RunConfig cfg = SmallConfig("gail { intrinsic_fraction: 0 skip_accuracy: 1 }");
  testing::DiscriminatorData data(cfg, 8, 0.25f);
  Rng rng(5);
  GailDiscriminator d(cfg, data.obs_dim, data.alloc_dim, rng);
  d.Train(data.obs, data.obs_n, data.flight, data.alloc, data.expert, data.norm, rng);
  Eigen::RowVectorXf full = Eigen::RowVectorXf::Zero(8), half = Eigen::RowVectorXf::Zero(8);
  d.AddIntrinsicReward(1.0, &full);
  d.AddIntrinsicReward(0.5, &half);
  for (int i = 0; i < 8; ++i) {
    EXPECT_LT(full[i], 0.0f);
    EXPECT_FLOAT_EQ(half[i], 0.5f * full[i]);
  }
}

// A world of a round that lacks one of its UAVs is a logic error, whichever UAV it lacks.
TEST(JoinWorlds, AWorldLackingAUavIsRefused) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "mappo"));
  const std::vector<Trajectory> batch = Rollout(core, 0);
  for (int missing = 0; missing < 4; ++missing) {
    Round round;
    for (int u = 0; u < 4; ++u) {
      if (u != missing) round.batches.push_back({u, {&batch[u]}});
    }
    EXPECT_THROW(JoinWorlds(round, 4), std::logic_error) << "lacking UAV " << missing;
  }
}

// A checkpoint carries the counters: env_steps (48 after a round) and episodes (2).
TEST(RoundCounters, TheCheckpointCarriesEnvStepsAndEpisodes) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  ASSERT_FALSE(testing::Round(core, 0).empty());
  const checkpoint::Checkpoint c = core.ToCheckpoint();
  EXPECT_EQ(c.counters().env_steps(), 48);
  EXPECT_EQ(c.counters().episodes(), 2);
}

// The weights a worker receives carry the observation normaliser's mean: after PPO's first
// update, the mean of that batch (UAV 0's 12 steps).
TEST(PpoNormaliser, TheExportedWeightsCarryTheNormalisersMean) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  const Trajectory t = Rollout(core, 0)[0];
  ASSERT_FALSE(testing::Round(core, 0).empty());
  const ActorWeights w = core.Weights(0);
  const int od = t.obs_dim;
  for (int d : {0, 1, 2}) {
    double mean = 0;
    for (int c = 0; c < 12; ++c) mean += t.obs[c * od + d] / 12.0;
    EXPECT_NEAR(w.obs_mean[d], mean, 1e-6) << "component " << d;
  }
}

// The off-policy figures: replay_size is what the replay holds (12 transitions a round for
// DDPG's agent, 24 after two), beside the round's transitions (12).
TEST(OffPolicyFigures, ReplaySizeIsTheBuffersFill) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ddpg"));
  ASSERT_FALSE(testing::Round(core, 0).empty());
  const std::vector<UpdateStats> stats = testing::Round(core, 1);
  ASSERT_EQ(stats.size(), 4u);
  EXPECT_EQ(stats[0].Get("replay_size"), 24.0);
  EXPECT_EQ(stats[0].samples, 12);
}

}  // namespace
}  // namespace uavmec::rl
