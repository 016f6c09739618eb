// Update rules of the learners pinned by hand values or by what an update must not depend on:
// the flight log-std's entropy bonus and floor, the discriminator's shuffled minibatches, advantage
// normalisation per minibatch, target-KL's 1.5 factor, the allocation entropy bonus, return
// scaling's restart at each episode end, the discriminator's clipped flight input and
// gradient-penalty weight, MAPPO's joint normaliser count and per-UAV critic heads, DDPG's terminal
// targets, MADDPG's per-agent rewards, episodes/s after a resume, the Expert's sample count, the
// policy-lag bound and the round's episode figures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "nn/distributions.h"
#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "rl/actor.h"
#include "rl/dppoil.h"
#include "rl/expert_buffer.h"
#include "rl/gail.h"
#include "rl/mappo.h"
#include "rl/metrics.h"
#include "rl/ppo.h"
#include "rl/ppo_util.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::AddExpertPairs;
using testing::DiscriminatorData;
using testing::Rollout;
using testing::SmallConfig;

// UAV 0's trajectory of batch 0 (SmallConfig: 2 episodes of 6 slots), played by a fresh PPO core.
Trajectory UavZeroBatch(const config::RunConfig& cfg) {
  LearnerCore core(WithAlgorithm(cfg, "ppo"));
  return Rollout(core, 0)[0];
}

PpoAgent MakeAgent(const config::RunConfig& cfg) {
  const sim::SimParams p = config::ToSimParams(cfg);
  return PpoAgent(cfg, p.ObsDim(), p.AllocDim(), cfg.run().replicas(), /*own_critic=*/true, 1);
}

// One whole PPO update of `agent` on `t`: the order Ppo::Update runs an agent's steps in.
void UpdateOn(PpoAgent& agent, const Trajectory& t, PpoStats* stats) {
  agent.BeginUpdate({&t}, stats);
  agent.EstimateValues();
  agent.ComputeAdvantages(stats);
  agent.Epochs(stats);
}

std::vector<float> Copy(nn::Span<const float> s) { return {s.begin(), s.end()}; }

// gail.skip_accuracy: while D already tells the batch's expert from its agent pairs more often
// than this, the update takes no step (steps_skipped = 1, weights as they were); at 1 it always
// steps. Expert pairs (flight 0.5) and agent pairs (flight -0.5) here are told apart by half of
// a fresh D at least, so a limit of 0 skips.
TEST(GailDiscriminatorSkip, AnAccurateEnoughDiscriminatorTakesNoStep) {
  auto train = [](double skip_accuracy, DiscriminatorFigures* figures) {
    config::RunConfig cfg = SmallConfig();
    cfg.mutable_gail()->set_skip_accuracy(skip_accuracy);
    const DiscriminatorData b(cfg, 12, -0.5f);
    Rng init(11), rng(12);
    GailDiscriminator disc(cfg, b.obs_dim, b.alloc_dim, init);
    const std::vector<float> before = Copy(disc.Network().mlp->params());
    *figures = disc.Train(b.obs, b.obs, b.flight, b.alloc, b.expert, b.norm, rng);
    return Copy(disc.Network().mlp->params()) != before;
  };
  DiscriminatorFigures skipped, stepped;
  EXPECT_FALSE(train(0.0, &skipped));
  EXPECT_EQ(skipped.steps_skipped, 1);
  EXPECT_TRUE(train(1.0, &stepped));
  EXPECT_EQ(stepped.steps_skipped, 0);
  EXPECT_GT(stepped.accuracy, 0.0);
}

// Each epoch deals the agent pairs into minibatches in a fresh random order (the expert pairs
// are a random draw already), so no minibatch always holds the same part of the rollout, e.g.
// its last slots. Agent pair i carries the marker i / 10 as its first flight component; with 8
// pairs in 2 minibatches the last step holds 4 distinct pairs, and over 10 seeds not always
// pairs 4-7.
TEST(GailDiscriminatorMinibatches, AgentPairsAreDealtInAShuffledOrder) {
  const config::RunConfig cfg = SmallConfig("gail { epochs: 1 } ppo { minibatches: 2 }");
  const int n = 8, m = n / 2;
  DiscriminatorData b(cfg, n, 0.0f);
  for (int i = 0; i < n; ++i) b.flight(0, i) = 0.1f * static_cast<float>(i);
  const int obs_dim = b.obs_dim;
  int seeds_not_last_four = 0;
  for (int seed = 1; seed <= 10; ++seed) {
    Rng init(11), rng(static_cast<std::uint64_t>(seed));
    GailDiscriminator disc(cfg, obs_dim, b.alloc_dim, init);
    disc.Train(b.obs, b.obs, b.flight, b.alloc, b.expert, b.norm, rng);
    const Eigen::MatrixXf& last = disc.last_minibatch();
    ASSERT_EQ(last.cols(), 2 * m);
    std::vector<int> pairs;
    for (int j = m; j < 2 * m; ++j) pairs.push_back(std::lround(10.0f * last(obs_dim, j)));
    std::sort(pairs.begin(), pairs.end());
    EXPECT_EQ(std::unique(pairs.begin(), pairs.end()), pairs.end()) << "seed " << seed;
    EXPECT_GE(pairs.front(), 0) << "seed " << seed;
    EXPECT_LT(pairs.back(), n) << "seed " << seed;
    if (pairs != std::vector<int>{4, 5, 6, 7}) ++seeds_not_last_four;
  }
  EXPECT_GT(seeds_not_last_four, 0);
}

// The gradient penalty is taken at random points between each expert pair and the agent pair
// beside it in the minibatch (x = u e + (1 - u) a, u uniform in [0, 1]): every interpolate of the
// last step lies on its segment, and their u spread over the interval.
TEST(GailDiscriminatorPenalty, InterpolatesLieBetweenTheirExpertAndAgentPairs) {
  const config::RunConfig cfg =
      SmallConfig("gail { epochs: 1 gradient_penalty: 1 } ppo { minibatches: 1 }");
  const int n = 16;
  const DiscriminatorData b(cfg, n, -0.75f);  // the expert pairs fly (0.5, 0.5)
  const int obs_dim = b.obs_dim;
  Rng init(11), rng(12);
  GailDiscriminator disc(cfg, obs_dim, b.alloc_dim, init);
  disc.Train(b.obs, b.obs, b.flight, b.alloc, b.expert, b.norm, rng);
  const Eigen::MatrixXf& pairs = disc.last_minibatch();
  const Eigen::MatrixXf& x = disc.last_interpolates();
  ASSERT_EQ(x.cols(), n);
  ASSERT_EQ(pairs.cols(), 2 * n);
  double u_min = 1, u_max = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXf e = pairs.col(i), a = pairs.col(n + i);
    // The flight rows differ by 1.25 in every pair, so they give u; every row must agree.
    const int row = obs_dim;
    const double u = (double(x(row, i)) - a(row)) / (double(e(row)) - a(row));
    EXPECT_GE(u, 0.0);
    EXPECT_LE(u, 1.0);
    for (int d = 0; d < x.rows(); ++d) {
      EXPECT_NEAR(x(d, i), u * e(d) + (1 - u) * a(d), 1e-5) << "pair " << i << " row " << d;
    }
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
  }
  EXPECT_LT(u_min, 0.3);
  EXPECT_GT(u_max, 0.7);
}

// Fisher-Yates deals every order of the minibatch columns alike: 6,000 shuffles of three
// columns give each of the 6 orders 1,000 +- 120 times (4 standard deviations), where an
// off-by-one draw (Sattolo's cycles) gives only 2 of them.
TEST(MinibatchShuffle, EveryOrderIsEquallyLikely) {
  Rng rng(9);
  std::map<std::vector<int>, int> seen;
  for (int k = 0; k < 6000; ++k) {
    std::vector<int> v = {0, 1, 2};
    Shuffle(v, rng);
    ++seen[v];
  }
  EXPECT_EQ(seen.size(), 6u);
  for (const auto& [order, count] : seen) {
    EXPECT_NEAR(count, 1000, 120) << order[0] << order[1] << order[2];
  }
}

// The flight entropy bonus c H, dH/dlog_std = 1, widens the Gaussian. With c = 1000 it outweighs
// the surrogate, every step's clipped gradient on log_std has the same sign, and Adam moves each
// log_std by just under lr a step: 2 epochs x 2 minibatches x 5e-4 = 2e-3 in all.
TEST(PpoUpdate, FlightEntropyBonusRaisesTheLogStdByAboutLrPerStep) {
  const config::RunConfig cfg =
      SmallConfig("ppo { entropy_coef_flight: 1000 target_kl: 0 epochs: 2 minibatches: 2 }");
  const Trajectory t = UavZeroBatch(cfg);
  PpoAgent agent = MakeAgent(cfg);
  PpoStats stats;
  UpdateOn(agent, t, &stats);
  const double steps = 2 * 2, lr = 5e-4, initial = -0.5;
  for (int d = 0; d < 2; ++d) {
    const double rise = agent.actor().log_std()[d] - initial;
    EXPECT_GT(rise, 0.9 * steps * lr) << "dimension " << d;
    EXPECT_LT(rise, 1.0001 * steps * lr) << "dimension " << d;
  }
}

// network.min_log_std floors the flight log-std after every step: an actor started at -3 with a
// floor of -1 leaves its first update at exactly -1.
TEST(PpoUpdate, FlightLogStdIsFlooredAtMinLogStd) {
  const config::RunConfig cfg = SmallConfig("network { initial_log_std: -3 min_log_std: -1 }");
  const Trajectory t = UavZeroBatch(cfg);
  PpoAgent agent = MakeAgent(cfg);
  ASSERT_EQ(agent.actor().log_std()[0], -3.0f);
  PpoStats stats;
  UpdateOn(agent, t, &stats);
  EXPECT_EQ(agent.actor().log_std()[0], -1.0f);
  EXPECT_EQ(agent.actor().log_std()[1], -1.0f);
}

// Advantages are normalised per minibatch, (A - mean) / (std + 1e-8): a batch in which every
// advantage is the same carries no preference, so with the entropy bonuses off the policies do
// not move at all. Every reward 1, every value 0 and lambda = 0 make A_t = r_t = 1 for each step.
TEST(PpoUpdate, EqualAdvantagesLeaveThePoliciesUnchanged) {
  const config::RunConfig cfg =
      SmallConfig("ppo { gae_lambda: 0 entropy_coef_flight: 0 entropy_coef_alloc: 0 }");
  const Trajectory t = UavZeroBatch(cfg);
  PpoAgent agent = MakeAgent(cfg);
  PpoStats stats;
  agent.BeginUpdate({&t}, &stats);
  agent.reward().setConstant(1.0f);
  agent.values() = Eigen::RowVectorXf::Zero(agent.columns());
  agent.ComputeAdvantages(&stats);
  const std::vector<float> flight = Copy(agent.actor().flight().params());
  const std::vector<float> alloc = Copy(agent.actor().alloc().params());
  const Eigen::VectorXf log_std = agent.actor().log_std();
  agent.Epochs(&stats);
  EXPECT_EQ(Copy(agent.actor().flight().params()), flight);
  EXPECT_EQ(Copy(agent.actor().alloc().params()), alloc);
  EXPECT_EQ(agent.actor().log_std(), log_std);
}

// The discriminator sees the agent's flight action clipped to [-1, 1], as the world applies it:
// a sampled 4 and a sampled 1 are the same action, so they train D identically and earn the same
// intrinsic reward.
TEST(GailDiscriminatorInput, FlightBeyondTheClipCountsAsTheClippedAction) {
  const config::RunConfig cfg = SmallConfig("gail { epochs: 2 }");
  const sim::SimParams p = config::ToSimParams(cfg);
  const int obs_dim = p.ObsDim(), alloc_dim = p.AllocDim(), n = 12;
  Rng data(3);
  Eigen::MatrixXf obs(obs_dim, n), flight(kFlightDim, n), alloc(alloc_dim, n);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < obs_dim; ++d) obs(d, i) = static_cast<float>(data.Uniform(-1, 1));
    for (int d = 0; d < kFlightDim; ++d) flight(d, i) = static_cast<float>(data.Uniform(-1, 1));
    alloc.col(i).setConstant(1.0f / alloc_dim);
  }
  flight(0, 1) = 1.0f;
  flight(1, 5) = -1.0f;
  Eigen::MatrixXf wild = flight;
  wild(0, 1) = 4.0f;
  wild(1, 5) = -4.0f;
  ExpertBuffer expert(obs_dim, alloc_dim, n);
  AddExpertPairs(obs, alloc_dim, &expert);
  nn::RunningMeanStd norm(obs_dim);
  norm.Update(obs);

  auto train = [&](const Eigen::MatrixXf& f, std::vector<float>* params) {
    Rng init(11), rng(12);
    GailDiscriminator disc(cfg, obs_dim, alloc_dim, init);
    disc.Train(obs, obs, f, alloc, expert, norm, rng);
    Eigen::RowVectorXf reward = Eigen::RowVectorXf::Zero(n);
    disc.AddIntrinsicReward(1.0, &reward);
    *params = Copy(disc.Network().mlp->params());
    return reward;
  };
  std::vector<float> params_clipped, params_wild;
  const Eigen::RowVectorXf clipped = train(flight, &params_clipped);
  const Eigen::RowVectorXf beyond = train(wild, &params_wild);
  EXPECT_EQ(params_wild, params_clipped);
  EXPECT_EQ(beyond, clipped);
}

// Target-KL stops a policy once its epoch-mean approx-KL passes 1.5 x ppo.target_kl. With one
// minibatch an epoch is one step, and the first two epochs' KLs e1, e2 are measured with the
// limit off (1 epoch: e1; 2 epochs: the mean of e1 and e2). A target of max(e1, e2) / 1.2 (1.5 x
// target = 1.25 max) lets all 3 epochs run; one of max / 1.6 (1.5 x target = 0.94 max) stops the
// flight policy before its third epoch.
TEST(PpoUpdate, TargetKlStopsAPolicyPastOnePointFiveTimesTheTarget) {
  auto flight_epochs = [](double target_kl, int epochs, double* approx_kl) {
    config::RunConfig cfg = SmallConfig("ppo { minibatches: 1 }");
    cfg.mutable_ppo()->set_epochs(epochs);
    cfg.mutable_ppo()->set_target_kl(target_kl);
    const Trajectory t = UavZeroBatch(cfg);
    PpoAgent agent = MakeAgent(cfg);
    PpoStats stats;
    UpdateOn(agent, t, &stats);
    if (approx_kl) *approx_kl = stats.approx_kl_flight;
    return stats.flight_epochs;
  };
  double e1 = 0, mean_kl = 0;
  ASSERT_EQ(flight_epochs(0, 1, &e1), 1.0);
  ASSERT_EQ(flight_epochs(0, 2, &mean_kl), 2.0);
  const double e2 = 2 * mean_kl - e1, most = std::max(e1, e2);
  ASSERT_GT(e1, 0);
  ASSERT_GT(e2, 0);
  EXPECT_EQ(flight_epochs(most / 1.2, 3, nullptr), 3.0);
  EXPECT_LT(flight_epochs(most / 1.6, 3, nullptr), 3.0);
}

// The limit applies to the epoch's mean over its minibatches, not to their sum: with four
// minibatches, a target whose 1.5x is twice the first epoch's mean KL M (half its sum 4M) lets
// the second epoch run for both policies.
TEST(PpoUpdate, TargetKlLimitsTheEpochMeanOverMinibatchesNotTheirSum) {
  auto run = [](double target_kl, int epochs, PpoStats* stats) {
    config::RunConfig cfg = SmallConfig("ppo { minibatches: 4 }");
    cfg.mutable_ppo()->set_epochs(epochs);
    cfg.mutable_ppo()->set_target_kl(target_kl);
    const Trajectory t = UavZeroBatch(cfg);
    PpoAgent agent = MakeAgent(cfg);
    UpdateOn(agent, t, stats);
  };
  PpoStats first;
  run(0, 1, &first);  // one epoch, no limit: approx_kl_* is that epoch's mean over 4 steps
  ASSERT_EQ(first.flight_epochs, 1.0);
  ASSERT_GT(first.approx_kl_flight, 0);
  ASSERT_GT(first.approx_kl_alloc, 0);
  PpoStats flight, alloc;
  run(2 * first.approx_kl_flight / 1.5, 2, &flight);
  run(2 * first.approx_kl_alloc / 1.5, 2, &alloc);
  EXPECT_EQ(flight.flight_epochs, 2.0);
  EXPECT_EQ(alloc.alloc_epochs, 2.0);
}

// The allocation policy's entropy bonus c H (Dirichlet entropy) widens it: with c = 1000 it
// outweighs the surrogate, and the mean entropy over the batch's observations rises.
TEST(PpoUpdate, AllocationEntropyBonusRaisesTheDirichletEntropy) {
  const config::RunConfig cfg =
      SmallConfig("ppo { entropy_coef_alloc: 1000 entropy_coef_flight: 0 target_kl: 0 }");
  const Trajectory t = UavZeroBatch(cfg);
  PpoAgent agent = MakeAgent(cfg);
  PpoStats stats;
  agent.BeginUpdate({&t}, &stats);
  auto mean_entropy = [&] {
    const Eigen::MatrixXf z = agent.actor().alloc().Forward(agent.obs_normalized());
    Eigen::RowVectorXf h;
    nn::Dirichlet<float>::Entropy(z, &h);
    return h.cast<double>().mean();
  };
  const double before = mean_entropy();
  agent.EstimateValues();
  agent.ComputeAdvantages(&stats);
  agent.Epochs(&stats);
  EXPECT_GT(mean_entropy(), before + 1e-3);
}

// Return scaling (ppo.scale_returns) restarts the running return R <- gamma R + r after each
// episode's last slot. Every reward 1 and gamma 0.5: each episode's R runs 1, 1.5, 1.75, 1.875,
// 1.9375, 1.96875 (mean 1.671875, population variance 0.114501953125), in every update alike, so
// both updates scale a reward of 1 to 1 / sqrt(0.114501953125 + 1e-8) = 2.95524529. R carried over
// into the next update's episodes would change the variance there (to 0.0833: 3.4638).
TEST(PpoUpdate, ReturnScalingRestartsTheReturnAtEachEpisodeEnd) {
  const config::RunConfig cfg = SmallConfig("ppo { gamma: 0.5 scale_returns: true }");
  const Trajectory t = UavZeroBatch(cfg);
  PpoAgent agent = MakeAgent(cfg);
  for (int update = 0; update < 2; ++update) {
    PpoStats stats;
    agent.BeginUpdate({&t}, &stats);
    agent.reward().setConstant(1.0f);
    agent.ScaleRewards();
    for (int i = 0; i < agent.columns(); ++i) {
      EXPECT_NEAR(agent.reward()[i], 2.9552452888056964, 1e-5) << "update " << update << " " << i;
    }
  }
}

// The discriminator's loss is BCE + c P with P = mean_i (||dD_logit/dx (x_i)|| - 1)^2 on the
// interpolates, c = gail.gradient_penalty. A hand-made discriminator isolates the c P term: all
// inputs are 0 and the biases 0, so every logit is 0, D = 1/2, and the BCE gradients of the
// expert and agent halves cancel exactly. Its one hidden layer (2 tanh units) has W1 = [e0; e1]
// and the head w2 = (3, 4): at x = 0, h = 0, so the input gradient is g = W1^T w2 = (3, 4, 0, ..)
// with ||g|| = 5, and dP/dg = 2 (5 - 1) g / 5 = 1.6 g. With c = 10:
//   dL/dw2_j = c s_j (W1 dP/dg)_j = (48, 64); dL/dW1_jk = c (dP/dg)_k w2_j =
//   [[144, 192], [192, 256]] in the first two input columns; every other gradient is 0 (the
//   tanh slope is flat at h = 0, so neither the biases nor the other inputs feel P).
// Adam's first step moves a parameter by -lr g / (|g| + eps); lr 0.1 and eps 16 keep the size of
// g in the step, so half the weight (c = 5) or twice it would give other values.
TEST(GailDiscriminatorPenalty, OneStepMovesTheWeightsByTheHandComputedPenaltyGradient) {
  config::RunConfig cfg = SmallConfig(
      "network { hidden: 2 layers: 1 learning_rate: 0.1 adam_epsilon: 16 max_grad_norm: 1e6 } "
      "ppo { minibatches: 1 } gail { epochs: 1 gradient_penalty: 10 mask_unused_alloc: false }");
  const int obs_dim = 3, alloc_dim = 2, n = 8;  // 2n = 16 pairs: the BCE halves cancel exactly
  Rng init(1), rng(2);
  GailDiscriminator disc(cfg, obs_dim, alloc_dim, init);
  nn::Mlp<float>& mlp = *disc.Network().mlp;
  ASSERT_EQ(mlp.num_layers(), 2);
  ASSERT_EQ(mlp.weight(0).rows(), 2);
  ASSERT_EQ(mlp.weight(0).cols(), obs_dim + kFlightDim + alloc_dim);
  for (float& w : mlp.params()) w = 0.0f;
  mlp.weight(0)(0, 0) = 1.0f;
  mlp.weight(0)(1, 1) = 1.0f;
  mlp.weight(1)(0, 0) = 3.0f;
  mlp.weight(1)(0, 1) = 4.0f;

  ExpertBuffer expert(obs_dim, alloc_dim, n);
  ExpertSamples s;
  s.obs_dim = obs_dim;
  s.alloc_dim = alloc_dim;
  s.count = n;
  s.obs.assign(n * obs_dim, 0.0f);
  s.flight.assign(n * kFlightDim, 0.0f);
  s.alloc.assign(n * alloc_dim, 0.0f);
  ASSERT_EQ(expert.Add(s), 0);
  const Eigen::MatrixXf obs = Eigen::MatrixXf::Zero(obs_dim, n);
  const Eigen::MatrixXf flight = Eigen::MatrixXf::Zero(kFlightDim, n);
  const Eigen::MatrixXf alloc = Eigen::MatrixXf::Zero(alloc_dim, n);
  const nn::RunningMeanStd norm(obs_dim);  // empty: mean 0, variance 1
  const DiscriminatorFigures f = disc.Train(obs, obs, flight, alloc, expert, norm, rng);
  ASSERT_EQ(f.steps_skipped, 0);
  EXPECT_NEAR(f.expert_d, 0.5, 1e-7);
  EXPECT_NEAR(f.agent_d, 0.5, 1e-7);

  auto stepped = [](double w, double g) { return w - 0.1 * g / (std::abs(g) + 16.0); };
  const double tol = 1e-6;
  EXPECT_NEAR(mlp.weight(1)(0, 0), stepped(3, 48), tol);   // 2.925
  EXPECT_NEAR(mlp.weight(1)(0, 1), stepped(4, 64), tol);   // 3.92
  EXPECT_NEAR(mlp.weight(0)(0, 0), stepped(1, 144), tol);  // 0.91
  EXPECT_NEAR(mlp.weight(0)(0, 1), stepped(0, 192), tol);
  EXPECT_NEAR(mlp.weight(0)(1, 0), stepped(0, 192), tol);
  EXPECT_NEAR(mlp.weight(0)(1, 1), stepped(1, 256), tol);
  // No gradient, no step: the other input columns and every bias stay 0.
  for (int j = 0; j < 2; ++j) {
    for (int k = 2; k < mlp.weight(0).cols(); ++k) EXPECT_EQ(mlp.weight(0)(j, k), 0.0f);
    EXPECT_EQ(mlp.bias(0)(j), 0.0f);
  }
  EXPECT_EQ(mlp.bias(1)(0), 0.0f);
}

// MAPPO's joint observation normaliser counts every joint column once: the first batch seeds it,
// later ones are added after their epochs. SmallConfig: 1 world x 2 replicas x 6 slots = 12
// columns an update, so 24 after two.
TEST(MappoUpdate, JointNormaliserCountsEachColumnOnce) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "mappo"));
  testing::Round(core, 0);
  testing::Round(core, 1);
  const checkpoint::Checkpoint c = core.ToCheckpoint();
  ASSERT_EQ(c.algorithm_state().stats_size(), 1);
  EXPECT_EQ(c.algorithm_state().stats(0).count(), 24);
  for (const auto& a : c.agents()) EXPECT_EQ(a.obs_stats().count(), 24);
}

// The networks of agent `a` called `name` in a checkpoint.
checkpoint::Network* FindNetwork(checkpoint::Checkpoint* c, int a, const std::string& name) {
  for (auto& n : *c->mutable_agents(a)->mutable_networks()) {
    if (n.name() == name) return &n;
  }
  ADD_FAILURE() << "no network " << name;
  return nullptr;
}

std::vector<float> Params(checkpoint::Checkpoint c, int a, const std::string& name) {
  const checkpoint::Network* n = FindNetwork(&c, a, name);
  return n ? std::vector<float>(n->params().begin(), n->params().end()) : std::vector<float>{};
}

// MAPPO's central critic in a checkpoint (kept beside the agents, in the algorithm's state).
std::vector<float> CentralCriticParams(const checkpoint::Checkpoint& c) {
  for (const auto& n : c.algorithm_state().networks()) {
    if (n.name() == "central_critic") return {n.params().begin(), n.params().end()};
  }
  ADD_FAILURE() << "no central_critic";
  return {};
}

// DDPG's target is y = scale r + gamma (1 - done) Q'(o', mu'(o')): with one-slot episodes every
// transition is terminal, so the target networks cannot reach the update. Two learners that
// differ only in their target critic must end the update with the same online networks. MADDPG's
// minibatch is set far above the replay's 8 transitions: DDPG sampling by it would take no step.
TEST(DdpgUpdate, TerminalTransitionsDoNotBootstrapFromTheTargetCritic) {
  const config::RunConfig cfg =
      WithAlgorithm(SmallConfig("scenario { slots: 1 } run { replicas: 8 } ppo { minibatches: 1 } "
                                "exploration { warmup_transitions: 0 } "
                                "ddpg { minibatch: 4 maddpg_minibatch: 1000 "
                                "gradient_steps_ratio: 0.5 }"),
                    "ddpg");
  LearnerCore plain(cfg), shifted(cfg);
  checkpoint::Checkpoint c = plain.ToCheckpoint();
  for (float& w : *FindNetwork(&c, 0, "target_critic")->mutable_params()) w += 0.25f;
  shifted.Restore(c);
  const std::vector<Trajectory> batch = Rollout(plain, 0);
  for (const Trajectory& t : batch) {
    plain.AddTrajectory(t);
    shifted.AddTrajectory(t);
  }
  const std::vector<UpdateStats> stats = plain.UpdateReady();
  ASSERT_EQ(shifted.UpdateReady().size(), stats.size());
  ASSERT_FALSE(stats.empty());
  EXPECT_EQ(stats[0].Get("gradient_steps"), 4);  // 0.5 x 8 transitions
  const checkpoint::Checkpoint a = plain.ToCheckpoint(), b = shifted.ToCheckpoint();
  ASSERT_NE(Params(a, 0, "target_critic"), Params(b, 0, "target_critic"));
  for (const char* name : {"critic", "flight", "alloc"}) {
    EXPECT_EQ(Params(a, 0, name), Params(b, 0, name)) << name;
  }
}

// DDPG's and MADDPG's critic target is reward_scale x r + gamma Q'. Every reward doubled with
// the scale halved (both exact in binary) must train the same networks bit for bit; a target
// that left the scale out would see twice the rewards.
TEST(OffPolicyTargets, RewardScaleMultipliesEveryRewardInTheTarget) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    const config::RunConfig cfg = WithAlgorithm(
        SmallConfig("exploration { warmup_transitions: 0 } "
                    "ddpg { minibatch: 8 maddpg_minibatch: 8 gradient_steps_ratio: 0.25 "
                    "reward_scale: 1 }"),
        algo);
    config::RunConfig halved = cfg;
    halved.mutable_ddpg()->set_reward_scale(0.5);
    LearnerCore plain(cfg), doubled(halved);
    std::vector<Trajectory> batch = Rollout(plain, 0);
    for (const Trajectory& t : batch) plain.AddTrajectory(t);
    for (Trajectory& t : batch) {
      for (float& r : t.reward) r *= 2.0f;
      doubled.AddTrajectory(t);
    }
    const std::vector<UpdateStats> stats = plain.UpdateReady();
    ASSERT_FALSE(stats.empty()) << algo;
    ASSERT_FALSE(doubled.UpdateReady().empty()) << algo;
    ASSERT_GT(stats[0].Get("gradient_steps"), 0) << algo;
    const checkpoint::Checkpoint a = plain.ToCheckpoint(), b = doubled.ToCheckpoint();
    for (int agent = 0; agent < a.agents_size(); ++agent) {
      for (const char* name : {"critic", "flight", "alloc"}) {
        EXPECT_EQ(Params(a, agent, name), Params(b, agent, name)) << algo << " " << name;
      }
    }
  }
}

// MADDPG's critic a regresses on UAV a's own reward: changing UAV 1's rewards changes agent 1's
// critic and leaves agent 0's networks exactly as they were. One gradient step (0.05 x 12
// transitions rounds to 1): from a second step on, agent 0's target would see agent 1's target
// actor, which has learned from UAV 1's rewards by then. DDPG's minibatch is set far above the
// replay's 12 joint transitions: MADDPG sampling by it would take no step.
TEST(MaddpgUpdate, EachCriticLearnsFromItsOwnUavsReward) {
  const config::RunConfig cfg = WithAlgorithm(
      SmallConfig("exploration { warmup_transitions: 0 } "
                  "ddpg { minibatch: 1000 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 }"),
      "maddpg");
  LearnerCore same(cfg), other(cfg);
  std::vector<Trajectory> batch = Rollout(same, 0);
  for (const Trajectory& t : batch) same.AddTrajectory(t);
  for (float& r : batch[1].reward) r += 1.0f;
  for (const Trajectory& t : batch) other.AddTrajectory(t);
  const std::vector<UpdateStats> stats = same.UpdateReady();
  ASSERT_FALSE(stats.empty());
  EXPECT_EQ(stats[0].Get("gradient_steps"), 1);
  ASSERT_FALSE(other.UpdateReady().empty());
  const checkpoint::Checkpoint a = same.ToCheckpoint(), b = other.ToCheckpoint();
  for (const char* name : {"critic", "flight", "alloc", "target_critic"}) {
    EXPECT_EQ(Params(a, 0, name), Params(b, 0, name)) << name;
  }
  EXPECT_NE(Params(a, 1, "critic"), Params(b, 1, "critic"));
}

// MAPPO's central critic has one head per UAV, and agent u's advantages use head u: changing
// head 0's weights (its row of the last layer) before the round changes agent 0's update and
// leaves agent 1's bit for bit as it was.
TEST(MappoUpdate, EachAgentsAdvantagesUseItsOwnCriticHead) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig(), "mappo");
  LearnerCore plain(cfg), shifted(cfg);
  checkpoint::Checkpoint c = plain.ToCheckpoint();
  checkpoint::Network* critic = nullptr;
  for (auto& n : *c.mutable_algorithm_state()->mutable_networks()) {
    if (n.name() == "central_critic") critic = &n;
  }
  ASSERT_NE(critic, nullptr);
  const sim::SimParams p = config::ToSimParams(cfg);
  nn::Mlp<float> mlp(LayerSizes(p.num_uavs * p.ObsDim(), cfg.mappo().critic_hidden(),
                                cfg.network().layers(), p.num_uavs));
  ASSERT_EQ(static_cast<std::size_t>(critic->params_size()), mlp.num_params());
  std::copy(critic->params().begin(), critic->params().end(), mlp.params().begin());
  const int head = mlp.num_layers() - 1;
  for (int j = 0; j < mlp.weight(head).cols(); ++j) mlp.weight(head)(0, j) += 0.5f;
  for (int i = 0; i < critic->params_size(); ++i) critic->set_params(i, mlp.params()[i]);
  shifted.Restore(c);
  for (const Trajectory& t : Rollout(plain, 0)) {
    plain.AddTrajectory(t);
    shifted.AddTrajectory(t);
  }
  ASSERT_FALSE(plain.UpdateReady().empty());
  ASSERT_FALSE(shifted.UpdateReady().empty());
  const checkpoint::Checkpoint a = plain.ToCheckpoint(), b = shifted.ToCheckpoint();
  EXPECT_NE(Params(a, 0, "flight"), Params(b, 0, "flight"));
  for (const char* name : {"flight", "alloc"}) {
    EXPECT_EQ(Params(a, 1, name), Params(b, 1, name)) << name;
  }
}

// The central critic's input column for slot s of replica r stacks each UAV's observation of
// that very slot and replica. A trajectory stores its columns slot-major (slot s, replica r at
// s R + r); two replicas make a replica-major reading land elsewhere.
TEST(MappoUpdate, JointObservationsStackEachUavsSlotAndReplica) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig(), "mappo");
  ASSERT_GE(cfg.run().replicas(), 2);
  const AgentLayout layout = AgentLayout::FromConfig(cfg);
  Mappo mappo(cfg, layout);
  LearnerCore core(cfg);
  const std::vector<Trajectory> batch = Rollout(core, 0);
  Round round;
  round.progress = {0, cfg.run().episodes()};
  for (const Trajectory& t : batch) round.batches.push_back({t.uav, {&t}});
  mappo.Update(round, [](int count, const std::function<void(int)>& task) {
    for (int i = 0; i < count; ++i) task(i);
  });
  const Eigen::MatrixXf& joint = mappo.joint_observations();
  const int od = layout.obs_dim, replicas = cfg.run().replicas(), slots = batch[0].slots;
  ASSERT_EQ(joint.cols(), replicas * slots);
  ASSERT_EQ(joint.rows(), layout.num_uavs * od);
  for (const Trajectory& t : batch) {
    for (int r = 0; r < replicas; ++r) {
      for (int s = 0; s < slots; ++s) {
        for (int i = 0; i < od; ++i) {
          ASSERT_EQ(joint(t.uav * od + i, r * slots + s), t.obs[(s * replicas + r) * od + i])
              << "UAV " << t.uav << " replica " << r << " slot " << s;
        }
      }
    }
  }
}

// network.anneal_learning_rate's schedule by value: lr (1 - e / total), floored at 0.
TEST(LearningRateAnnealing, ScheduleByHand) {
  EXPECT_DOUBLE_EQ(AnnealedLearningRate(4e-4, {0, 40}), 4e-4);
  EXPECT_DOUBLE_EQ(AnnealedLearningRate(4e-4, {10, 40}), 3e-4);
  EXPECT_DOUBLE_EQ(AnnealedLearningRate(4e-4, {40, 40}), 0.0);
  EXPECT_DOUBLE_EQ(AnnealedLearningRate(4e-4, {50, 40}), 0.0);
}

// ...and applied to every network an update steps. Two rounds of one Adam step each (PPO
// family: 1 epoch, 1 minibatch; DDPG / MADDPG: one gradient step a round) over run.episodes 4:
// the second round starts at 2 of 4 episodes, so annealing halves its learning rates, and Adam's
// step lr m / (sqrt(v) + eps) with them; the first round (0 of 4) is the same with or without.
// Target networks follow their online ones by Polyak averaging, not by a learning rate.
TEST(LearningRateAnnealing, HalvesEveryStepHalfwayThroughTheRun) {
  using Named = std::vector<std::pair<std::string, std::vector<float>>>;
  auto all_params = [](const checkpoint::Checkpoint& c) {
    Named out;
    for (const auto& a : c.agents()) {
      for (const auto& n : a.networks()) {
        out.emplace_back(n.name(), std::vector<float>(n.params().begin(), n.params().end()));
      }
    }
    for (const auto& n : c.algorithm_state().networks()) {
      out.emplace_back(n.name(), std::vector<float>(n.params().begin(), n.params().end()));
    }
    return out;
  };
  for (const char* algo : {"ppo", "dppoil", "mappo", "ddpg", "maddpg"}) {
    auto train = [&](bool anneal, checkpoint::Checkpoint* after_first) {
      config::RunConfig cfg = WithAlgorithm(
          SmallConfig("run { episodes: 4 } ppo { epochs: 1 minibatches: 1 target_kl: 0 } "
                      "exploration { warmup_transitions: 0 } "
                      "ddpg { minibatch: 8 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 }"),
          algo);
      cfg.mutable_network()->set_anneal_learning_rate(anneal);
      LearnerCore core(cfg);
      if (std::string(algo) == "dppoil") testing::FillExpert(core);
      EXPECT_FALSE(testing::Round(core, 0).empty()) << algo;
      *after_first = core.ToCheckpoint();
      EXPECT_FALSE(testing::Round(core, 1).empty()) << algo;
      return core.ToCheckpoint();
    };
    checkpoint::Checkpoint plain_first, annealed_first;
    const Named plain = all_params(train(false, &plain_first));
    const Named annealed = all_params(train(true, &annealed_first));
    const Named start = all_params(plain_first);
    ASSERT_TRUE(start == all_params(annealed_first)) << algo << ": the first round differs";
    ASSERT_EQ(plain.size(), annealed.size());
    int compared = 0;
    for (std::size_t k = 0; k < plain.size(); ++k) {
      const std::string& name = plain[k].first;
      if (name.rfind("target", 0) == 0) continue;
      std::vector<double> ratios;
      for (std::size_t i = 0; i < plain[k].second.size(); ++i) {
        const double full = double(plain[k].second[i]) - start[k].second[i];
        const double half = double(annealed[k].second[i]) - start[k].second[i];
        if (std::abs(full) < 1e-5) continue;  // below float resolution of the ratio
        ratios.push_back(half / full);
      }
      ASSERT_GT(ratios.size(), 10u) << algo << " " << name;
      // A stochastic flight policy's last kFlightDim values are its log-std, which has an Adam of
      // its own: too few to move the median, so each is checked by itself (its second step sees
      // the same gradient either way, so it is exactly half).
      const bool stochastic = ActorKindOf(ParseAlgorithm(algo)) == ActorKind::kStochastic;
      if (name == "flight" && stochastic) {
        for (int d = 1; d <= kFlightDim; ++d) {
          const std::size_t i = plain[k].second.size() - d;
          const double full = double(plain[k].second[i]) - start[k].second[i];
          const double half = double(annealed[k].second[i]) - start[k].second[i];
          ASSERT_GT(std::abs(full), 1e-6) << algo << " log-std " << d;
          EXPECT_NEAR(half / full, 0.5, 0.01) << algo << " log-std " << d;
        }
      }
      // The median: an off-policy actor's second step also sees a critic that moved half as far,
      // which bends single ratios by a few percent.
      std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
      EXPECT_NEAR(ratios[ratios.size() / 2], 0.5, 0.03) << algo << " " << name;
      compared += static_cast<int>(ratios.size());
    }
    EXPECT_GT(compared, 100) << algo;
  }
}

// DDPG's and MADDPG's actors step at ddpg.actor_learning_rate and their critics at
// ddpg.critic_learning_rate. Adam's first step is lr m / (sqrt(v) + eps) with m = g and v = g^2
// after bias correction, so with eps tiny every parameter with a gradient moves by lr itself:
// one gradient step shows each network's rate as the median |change|.
TEST(OffPolicyLearningRates, ActorsStepAtTheActorRateAndCriticsAtTheCriticRate) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    config::RunConfig cfg = WithAlgorithm(
        SmallConfig("network { adam_epsilon: 1e-20 } exploration { warmup_transitions: 0 } "
                    "ddpg { minibatch: 8 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 "
                    "actor_learning_rate: 2e-4 critic_learning_rate: 3e-3 }"),
        algo);
    LearnerCore core(cfg);
    const checkpoint::Checkpoint before = core.ToCheckpoint();
    const std::vector<UpdateStats> stats = testing::Round(core, 0);
    ASSERT_FALSE(stats.empty()) << algo;
    ASSERT_EQ(stats[0].Get("gradient_steps"), 1) << algo;
    const checkpoint::Checkpoint after = core.ToCheckpoint();
    for (int agent = 0; agent < after.agents_size(); ++agent) {
      for (const auto& [name, lr] : std::vector<std::pair<std::string, double>>{
               {"flight", 2e-4}, {"alloc", 2e-4}, {"critic", 3e-3}}) {
        const std::vector<float> a = Params(before, agent, name), b = Params(after, agent, name);
        ASSERT_EQ(a.size(), b.size());
        std::vector<double> moved;
        for (std::size_t i = 0; i < a.size(); ++i) {
          if (a[i] != b[i]) moved.push_back(std::abs(double(b[i]) - a[i]));
        }
        ASSERT_GT(moved.size(), a.size() / 2) << algo << " " << name;
        std::nth_element(moved.begin(), moved.begin() + moved.size() / 2, moved.end());
        EXPECT_NEAR(moved[moved.size() / 2] / lr, 1.0, 0.01)
            << algo << " agent " << agent << " " << name;
      }
    }
  }
}

// ppo.normalize_observations off: no method gathers observation statistics (the policies then
// see the raw observations); on, each counts every agent step it learned from. Two rounds of
// SmallConfig: 2 x 12 agent steps per UAV.
TEST(ObservationNormalisation, OffLeavesEveryNormaliserEmptyOnCountsEachStepOnce) {
  for (const char* algo : {"ppo", "dppoil", "mappo", "ddpg", "maddpg"}) {
    for (const bool normalize : {false, true}) {
      config::RunConfig cfg = WithAlgorithm(SmallConfig("exploration { warmup_transitions: 0 } "
                                                        "ddpg { minibatch: 8 maddpg_minibatch: 8 "
                                                        "gradient_steps_ratio: 0.05 }"),
                                            algo);
      cfg.mutable_ppo()->set_normalize_observations(normalize);
      LearnerCore core(cfg);
      if (std::string(algo) == "dppoil") testing::FillExpert(core);
      ASSERT_FALSE(testing::Round(core, 0).empty()) << algo;
      ASSERT_FALSE(testing::Round(core, 1).empty()) << algo;
      const checkpoint::Checkpoint c = core.ToCheckpoint();
      const std::int64_t expected = normalize ? 24 : 0;
      for (const auto& a : c.agents()) EXPECT_EQ(a.obs_stats().count(), expected) << algo;
      for (const auto& st : c.algorithm_state().stats()) {
        EXPECT_EQ(st.count(), expected) << algo << " (joint)";
      }
    }
  }
}

// ddpg.replay_capacity bounds each replay (DDPG: one per agent, MADDPG: the joint one): after
// two rounds of 12 transitions a capacity of 18 holds 18, the oldest 6 overwritten.
TEST(OffPolicyReplay, HoldsAtMostReplayCapacityTransitions) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    const config::RunConfig cfg = WithAlgorithm(
        SmallConfig("exploration { warmup_transitions: 0 } "
                    "ddpg { minibatch: 8 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 "
                    "replay_capacity: 18 }"),
        algo);
    LearnerCore core(cfg);
    ASSERT_FALSE(testing::Round(core, 0).empty()) << algo;
    ASSERT_FALSE(testing::Round(core, 1).empty()) << algo;
    const checkpoint::Checkpoint c = core.ToCheckpoint();
    ASSERT_GT(c.algorithm_state().replays_size(), 0) << algo;
    for (const auto& r : c.algorithm_state().replays()) {
      EXPECT_EQ(r.capacity(), 18) << algo;
      EXPECT_EQ(r.size(), 18) << algo;
      EXPECT_EQ(r.added(), 24) << algo;
    }
  }
}

// DPPOIL's alpha: ALPHA_CONSTANT keeps gail.alpha for the whole run; the linear decay reaches 0
// at gail.alpha_decay_fraction of run.episodes (and a fraction of 0 turns it off from the start).
TEST(DppoilAlpha, ConstantOrLinearToZeroAtTheDecayFraction) {
  const config::RunConfig cfg = WithAlgorithm(
      SmallConfig("run { episodes: 100 } gail { alpha: 2 alpha_decay_fraction: 0.25 }"), "dppoil");
  const AgentLayout layout = AgentLayout::FromConfig(cfg);
  const Dppoil decaying(cfg, layout);
  EXPECT_DOUBLE_EQ(decaying.Alpha(0, 100), 2.0);
  EXPECT_DOUBLE_EQ(decaying.Alpha(5, 100), 2.0 * (1.0 - 5.0 / 25.0));
  EXPECT_DOUBLE_EQ(decaying.Alpha(25, 100), 0.0);
  EXPECT_DOUBLE_EQ(decaying.Alpha(60, 100), 0.0);
  config::RunConfig constant = cfg;
  constant.mutable_gail()->set_alpha_schedule(config::ALPHA_CONSTANT);
  const Dppoil fixed(constant, layout);
  EXPECT_DOUBLE_EQ(fixed.Alpha(0, 100), 2.0);
  EXPECT_DOUBLE_EQ(fixed.Alpha(60, 100), 2.0);
  config::RunConfig off = cfg;
  off.mutable_gail()->set_alpha_decay_fraction(0.0);
  EXPECT_DOUBLE_EQ(Dppoil(off, layout).Alpha(0, 100), 0.0);
}

// ppo.clip_epsilon reaches both policies' surrogates. Three epochs of one minibatch: the first
// step sees ratios of 1, the later ones ratios a step away from 1, each beyond a clip of 1e-9
// (clip fraction 1) and none beyond a clip of 10 (fraction 0): the mean fraction is above 0.6
// with the first and exactly 0 with the second.
TEST(PpoUpdate, ClipEpsilonIsTheConfigsForBothPolicies) {
  for (const char* eps : {"1e-9", "10"}) {
    const config::RunConfig cfg = SmallConfig(std::string("ppo { clip_epsilon: ") + eps +
                                              " epochs: 3 minibatches: 1 target_kl: 0 }");
    const Trajectory t = UavZeroBatch(cfg);
    PpoAgent agent = MakeAgent(cfg);
    PpoStats stats;
    UpdateOn(agent, t, &stats);
    if (std::string(eps) == "10") {
      EXPECT_EQ(stats.clip_fraction_flight, 0.0);
      EXPECT_EQ(stats.clip_fraction_alloc, 0.0);
    } else {
      EXPECT_GT(stats.clip_fraction_flight, 0.6);
      EXPECT_GT(stats.clip_fraction_alloc, 0.6);
    }
  }
}

// ppo.value_coef scales the critic's loss and so its gradient. Adam divides the scale out
// except against its epsilon (1e-5): a coefficient of 1e-12 leaves gradients far below it, and
// the critic (PPO's own, MAPPO's central one) barely moves, where the default moves it by about
// lr a step.
TEST(ValueLoss, ValueCoefScalesTheCriticsGradient) {
  auto critic_move = [](const char* algo, const char* coef) {
    const config::RunConfig cfg = WithAlgorithm(
        SmallConfig(std::string("ppo { epochs: 1 minibatches: 1 value_coef: ") + coef + " }"),
        algo);
    LearnerCore core(cfg);
    auto params = [&](const checkpoint::Checkpoint& c) {
      return std::string(algo) == "mappo" ? CentralCriticParams(c) : Params(c, 0, "critic");
    };
    const std::vector<float> before = params(core.ToCheckpoint());
    EXPECT_FALSE(testing::Round(core, 0).empty());
    const std::vector<float> after = params(core.ToCheckpoint());
    double largest = 0;
    for (std::size_t i = 0; i < before.size(); ++i) {
      largest = std::max(largest, std::abs(double(after[i]) - before[i]));
    }
    return largest;
  };
  for (const char* algo : {"ppo", "mappo"}) {
    EXPECT_GT(critic_move(algo, "0.5"), 2e-4) << algo;
    EXPECT_LT(critic_move(algo, "1e-12"), 1e-6) << algo;
  }
}

// gail.reward_clip bounds r_I = log D from below: with -0.01 the round's mean r_I is at least
// -0.01, where the default (-10) leaves a fresh discriminator's log D (about log 1/2) in it.
TEST(GailRewardClip, TheConfiguredClipBoundsTheIntrinsicReward) {
  auto lowest_mean_intrinsic = [](const char* clip) {
    LearnerCore core(WithAlgorithm(
        SmallConfig(std::string("gail { expert_buffer_episodes: 4 reward_clip: ") + clip + " }"),
        "dppoil"));
    testing::FillExpert(core);
    const std::vector<UpdateStats> stats = testing::Round(core, 0);
    EXPECT_FALSE(stats.empty());
    double lowest = 0;
    for (const auto& st : stats) lowest = std::min(lowest, st.Get("intrinsic_reward"));
    return lowest;
  };
  EXPECT_GE(lowest_mean_intrinsic("-0.01"), -0.01);
  EXPECT_LT(lowest_mean_intrinsic("-10"), -0.1);
}

// ddpg.tau is the Polyak rate the learners use: at 1 every target network equals its online
// network after the round (one gradient step), at 0 it is still the initial copy.
TEST(OffPolicyTargets, TauIsTheConfiguredPolyakRate) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    for (const char* tau : {"1", "0"}) {
      const config::RunConfig cfg = WithAlgorithm(
          SmallConfig(std::string("exploration { warmup_transitions: 0 } ddpg { minibatch: 8 "
                                  "maddpg_minibatch: 8 gradient_steps_ratio: 0.05 tau: ") +
                      tau + " }"),
          algo);
      LearnerCore core(cfg);
      const checkpoint::Checkpoint before = core.ToCheckpoint();
      ASSERT_FALSE(testing::Round(core, 0).empty()) << algo;
      const checkpoint::Checkpoint after = core.ToCheckpoint();
      for (int a = 0; a < after.agents_size(); ++a) {
        for (const char* name : {"critic", "flight", "alloc"}) {
          const std::string target = std::string("target_") + name;
          ASSERT_NE(Params(after, a, name), Params(before, a, name)) << algo << " " << name;
          if (std::string(tau) == "1") {
            EXPECT_EQ(Params(after, a, target), Params(after, a, name)) << algo << " " << target;
          } else {
            EXPECT_EQ(Params(after, a, target), Params(before, a, target)) << algo << " " << target;
          }
        }
      }
    }
  }
}

// mappo.critic_hidden sizes the central critic (not network.hidden, the actors' width).
TEST(MappoUpdate, CentralCriticHasCriticHiddenUnits) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig("mappo { critic_hidden: 16 }"), "mappo");
  const checkpoint::Checkpoint c = LearnerCore(cfg).ToCheckpoint();
  const sim::SimParams p = config::ToSimParams(cfg);
  const nn::Mlp<float> expected(
      LayerSizes(p.num_uavs * p.ObsDim(), 16, cfg.network().layers(), p.num_uavs));
  int found = 0;
  for (const auto& n : c.algorithm_state().networks()) {
    if (n.name() != "central_critic") continue;
    ++found;
    EXPECT_EQ(static_cast<std::size_t>(n.params_size()), expected.num_params());
  }
  EXPECT_EQ(found, 1);
}

// ddpg.maddpg_preactivation_l2 reaches MADDPG's actors: with 0 and with 0.1 the same round trains
// different actors (the penalty pulls on the pre-activations) and the same first critic step.
TEST(MaddpgUpdate, PreactivationPenaltyIsTheConfigured) {
  auto train = [](const char* l2) {
    LearnerCore core(WithAlgorithm(
        SmallConfig(std::string("exploration { warmup_transitions: 0 } ddpg { minibatch: 1000 "
                                "maddpg_minibatch: 8 gradient_steps_ratio: 0.05 "
                                "maddpg_preactivation_l2: ") +
                    l2 + " }"),
        "maddpg"));
    EXPECT_FALSE(testing::Round(core, 0).empty());
    return core.ToCheckpoint();
  };
  const checkpoint::Checkpoint off = train("0"), on = train("0.1");
  EXPECT_EQ(Params(off, 0, "critic"), Params(on, 0, "critic"));
  EXPECT_NE(Params(off, 0, "flight"), Params(on, 0, "flight"));
  EXPECT_NE(Params(off, 0, "alloc"), Params(on, 0, "alloc"));
}

// Without an RNG (evaluation, LearnedPolicy) a stochastic actor acts with its distributions'
// means: the flight head's output on the normalised observation, and alpha / sum(alpha) of the
// allocation head's concentrations; with one it samples around them.
TEST(StochasticActor, WithoutAnRngActsWithTheGaussianAndDirichletMeans) {
  const int obs_dim = 6, alloc_dim = 4, batch = 3;
  Actor actor(obs_dim, alloc_dim, 8, 2);
  Rng init(5), data(6);
  actor.Init(init, -0.5);
  Eigen::MatrixXf obs(obs_dim, batch), seen(obs_dim, 20);
  for (int i = 0; i < seen.size(); ++i) seen.data()[i] = static_cast<float>(data.Uniform(-3, 5));
  for (int i = 0; i < obs.size(); ++i) obs.data()[i] = static_cast<float>(data.Uniform(-3, 5));
  actor.obs_norm().Update(seen);
  Eigen::MatrixXf obs_n;
  actor.obs_norm().Normalize(obs, &obs_n);
  const Eigen::MatrixXf mean = actor.flight().Forward(obs_n);
  Eigen::MatrixXf alpha;
  nn::Dirichlet<float>::Concentrations(actor.alloc().Forward(obs_n), &alpha);
  Eigen::MatrixXf flight(kFlightDim, batch), alloc(alloc_dim, batch);
  actor.Act(obs.data(), batch, nullptr, flight.data(), alloc.data(), nullptr, nullptr);
  for (int i = 0; i < batch; ++i) {
    for (int d = 0; d < kFlightDim; ++d) EXPECT_EQ(flight(d, i), mean(d, i));
    const float total = alpha.col(i).sum();
    for (int k = 0; k < alloc_dim; ++k) EXPECT_NEAR(alloc(k, i), alpha(k, i) / total, 1e-6f);
  }
  Rng rng(7);
  Eigen::MatrixXf sampled_flight(kFlightDim, batch), sampled_alloc(alloc_dim, batch);
  std::vector<float> logp_f(batch), logp_a(batch);
  actor.Act(obs.data(), batch, &rng, sampled_flight.data(), sampled_alloc.data(), logp_f.data(),
            logp_a.data());
  EXPECT_NE(sampled_flight, mean);
  EXPECT_GT((sampled_alloc - alloc).cwiseAbs().maxCoeff(), 1e-3f);
}

// Async MAPPO takes the complete world with the oldest trajectory first (the one closest to
// going stale): with world X all at version 1 and world Y holding one version-0 trajectory,
// learning from both at once equals learning from Y, then X, bit for bit.
TEST(MappoUpdate, AsyncTakesTheWorldWithTheOldestTrajectoryFirst) {
  const config::RunConfig cfg = WithAlgorithm(
      SmallConfig("run { sync: false } ppo { max_policy_lag: 5 minibatches: 1 epochs: 1 }"),
      "mappo");
  auto start = [&] {
    auto core = std::make_unique<LearnerCore>(cfg);
    testing::Round(*core, 0);
    return core;
  };
  auto both = start(), y_then_x = start(), x_then_y = start();
  std::vector<Trajectory> x = Rollout(*both, 1), y = Rollout(*both, 2);
  y[0].policy_version = 0;
  for (const Trajectory& t : x) ASSERT_EQ(t.policy_version, 1);
  for (const Trajectory& t : x) both->AddTrajectory(t);
  for (const Trajectory& t : y) both->AddTrajectory(t);
  ASSERT_FALSE(both->UpdateReady().empty());
  both->UpdateReady();  // the second world, if the first call took one only
  for (const Trajectory& t : y) y_then_x->AddTrajectory(t);
  ASSERT_FALSE(y_then_x->UpdateReady().empty());
  for (const Trajectory& t : x) y_then_x->AddTrajectory(t);
  ASSERT_FALSE(y_then_x->UpdateReady().empty());
  for (const Trajectory& t : x) x_then_y->AddTrajectory(t);
  ASSERT_FALSE(x_then_y->UpdateReady().empty());
  for (const Trajectory& t : y) x_then_y->AddTrajectory(t);
  ASSERT_FALSE(x_then_y->UpdateReady().empty());
  EXPECT_EQ(both->version(0), 3);
  EXPECT_EQ(both->Weights(0).flight, y_then_x->Weights(0).flight);
  EXPECT_NE(both->Weights(0).flight, x_then_y->Weights(0).flight);  // the order matters
}

// A trajectory stores its columns slot-major (slot t of replica r at t R + r); the PPO agent
// lays each episode out contiguously (episode r's slot t at r T + t) for GAE. With two replicas
// a replica-major reading would put other steps there.
TEST(PpoUpdate, EachEpisodeIsLaidOutSlotBySlotFromTheSlotMajorTrajectory) {
  const config::RunConfig cfg = SmallConfig();
  const Trajectory t = UavZeroBatch(cfg);
  ASSERT_GE(t.replicas, 2);
  PpoAgent agent = MakeAgent(cfg);
  PpoStats stats;
  agent.BeginUpdate({&t}, &stats);
  const int reps = t.replicas, slots = t.slots, od = t.obs_dim;
  for (int r = 0; r < reps; ++r) {
    for (int s = 0; s < slots; ++s) {
      const int src = s * reps + r, dst = r * slots + s;
      for (int i = 0; i < od; ++i) {
        ASSERT_EQ(agent.raw_obs()(i, dst), t.obs[src * od + i]) << "replica " << r << " slot " << s;
      }
      for (int d = 0; d < kFlightDim; ++d) {
        ASSERT_EQ(agent.flight()(d, dst), t.flight[src * kFlightDim + d]);
      }
      ASSERT_EQ(agent.alloc()(0, dst), t.alloc[src * t.alloc_dim]);
      ASSERT_EQ(agent.reward()[dst], t.reward[src]);
    }
  }
}

// The critic's targets are the GAE returns A + V. With lambda = 1 they are the discounted
// returns themselves, whatever V is: rewards 1 and gamma 0.5 over 6-slot episodes give
// 2 - 0.5^(5 - t) at slot t (1.96875 at slot 0, 1 at the last), with every value set to 3.
TEST(PpoUpdate, CriticTargetsAreTheAdvantagesPlusTheValues) {
  const config::RunConfig cfg = SmallConfig("ppo { gamma: 0.5 gae_lambda: 1 }");
  const Trajectory t = UavZeroBatch(cfg);
  PpoAgent agent = MakeAgent(cfg);
  PpoStats stats;
  agent.BeginUpdate({&t}, &stats);
  agent.reward().setConstant(1.0f);
  agent.values() = Eigen::RowVectorXf::Constant(agent.columns(), 3.0f);
  agent.ComputeAdvantages(&stats);
  const Eigen::RowVectorXf& returns = agent.returns();
  ASSERT_EQ(returns.size(), agent.columns());
  const int slots = cfg.scenario().slots();
  for (int c = 0; c < returns.size(); ++c) {
    const int slot = c % slots;
    EXPECT_NEAR(returns[c], 2.0 - std::pow(0.5, slots - 1 - slot), 1e-5) << "column " << c;
  }
}

// MAPPO's central critic draws its minibatches from its own stream: with one minibatch an epoch
// is one step on the whole batch, so a different stream (another order of the same columns)
// must give the same step up to float rounding, as long as each observation keeps its own
// target.
TEST(MappoUpdate, CriticTargetsAreShuffledWithTheirObservations) {
  const config::RunConfig cfg =
      WithAlgorithm(SmallConfig("ppo { epochs: 1 minibatches: 1 }"), "mappo");
  LearnerCore plain(cfg), reshuffled(cfg);
  checkpoint::Checkpoint c = plain.ToCheckpoint();
  ASSERT_GT(c.algorithm_state().rng_state_size(), 0);
  c.mutable_algorithm_state()->set_rng_state(0, c.algorithm_state().rng_state(0) ^ 0x5a5a5a5aull);
  reshuffled.Restore(c);
  const std::vector<Trajectory> batch = Rollout(plain, 0);
  for (const Trajectory& t : batch) {
    plain.AddTrajectory(t);
    reshuffled.AddTrajectory(t);
  }
  ASSERT_FALSE(plain.UpdateReady().empty());
  ASSERT_FALSE(reshuffled.UpdateReady().empty());
  const std::vector<float> before = CentralCriticParams(c),
                           a = CentralCriticParams(plain.ToCheckpoint()),
                           b = CentralCriticParams(reshuffled.ToCheckpoint());
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  double moved = 0, apart = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    moved = std::max(moved, std::abs(double(a[i]) - before[i]));
    apart = std::max(apart, std::abs(double(a[i]) - b[i]));
  }
  EXPECT_GT(moved, 1e-4);
  EXPECT_LT(apart, 1e-6) << "the step moved parameters by up to " << moved;
}

// DDPG's and MADDPG's critic target bootstraps from Q'(o', mu'(o')) with the TARGET actor: on
// 6-slot episodes (most transitions not terminal), target flight and allocation actors shifted
// before the round change the critic's step.
TEST(OffPolicyTargets, TheTargetActorChoosesTheBootstrapAction) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    for (const char* target : {"target_flight", "target_alloc"}) {
      const config::RunConfig cfg = WithAlgorithm(
          SmallConfig("exploration { warmup_transitions: 0 } "
                      "ddpg { minibatch: 8 maddpg_minibatch: 8 gradient_steps_ratio: 0.05 }"),
          algo);
      LearnerCore plain(cfg), shifted(cfg);
      checkpoint::Checkpoint c = plain.ToCheckpoint();
      for (int a = 0; a < c.agents_size(); ++a) {
        for (float& w : *FindNetwork(&c, a, target)->mutable_params()) w += 0.5f;
      }
      shifted.Restore(c);
      for (const Trajectory& t : Rollout(plain, 0)) {
        plain.AddTrajectory(t);
        shifted.AddTrajectory(t);
      }
      ASSERT_FALSE(plain.UpdateReady().empty()) << algo;
      ASSERT_FALSE(shifted.UpdateReady().empty()) << algo;
      EXPECT_NE(Params(plain.ToCheckpoint(), 0, "critic"),
                Params(shifted.ToCheckpoint(), 0, "critic"))
          << algo << " " << target;
    }
  }
}

// A shared DDPG agent's replay takes every UAV's transitions, so its warm-up is
// exploration.warmup_transitions per UAV: 20 x 4 = 80. A round adds 4 x 12 = 48: no gradient step
// after the first round, steps after the second (96).
TEST(DdpgUpdate, ASharedAgentsWarmupCountsEveryUavsTransitions) {
  const config::RunConfig cfg = WithAlgorithm(
      SmallConfig("network { share_parameters: true } exploration { warmup_transitions: 20 } "
                  "ddpg { minibatch: 8 gradient_steps_ratio: 0.05 }"),
      "ddpg");
  LearnerCore core(cfg);
  const std::vector<UpdateStats> first = testing::Round(core, 0);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].Get("replay_size"), 48);
  EXPECT_EQ(first[0].Get("gradient_steps"), 0);
  const std::vector<UpdateStats> second = testing::Round(core, 1);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_GT(second[0].Get("gradient_steps"), 0);
}

// episodes/s counts the episodes of this process only: a learner resumed at 2 episodes that
// reaches 4 in 4 s ran 0.5 episodes/s.
TEST(RoundMetricsAfterResume, EpisodesPerSecondCountsOnlyThisProcesssEpisodes) {
  const config::RunConfig cfg = WithAlgorithm(SmallConfig(), "ppo");
  LearnerCore first(cfg);
  testing::Round(first, 0);
  LearnerCore resumed(cfg);
  resumed.Restore(first.ToCheckpoint());
  const std::int64_t start = resumed.episodes();
  ASSERT_EQ(start, 2);
  const std::vector<UpdateStats> stats = testing::Round(resumed, 1);
  ASSERT_EQ(resumed.episodes(), 4);
  const RoundMetrics m = MakeRoundMetrics(resumed, stats, 4.0, start);
  EXPECT_DOUBLE_EQ(m.episodes_per_s, 0.5);
}

// The Expert's samples are exactly the episodes asked for: 6 episodes in batches of 4 are
// episodes 0-3, then 4-5 alone (2 x 6 slots), the same samples as a batch of those two.
TEST(ExpertSampleCollection, APartialLastBatchHoldsOnlyTheEpisodesAskedFor) {
  const sim::SimParams p = config::ToSimParams(SmallConfig());
  const sim::Layout layout = sim::Layout::Generate(p);
  const auto six = CollectExpertSamples(p, layout, 4, 3, 0, 6);
  const auto tail = CollectExpertSamples(p, layout, 2, 3, 4, 2);
  for (int u = 0; u < p.num_uavs; ++u) {
    ASSERT_EQ(six[u].count, 6 * p.slots) << "uav " << u;
    ASSERT_EQ(six[u].obs.size(), static_cast<std::size_t>(six[u].count * p.ObsDim()));
    ASSERT_EQ(tail[u].count, 2 * p.slots);
    const std::size_t first_tail = static_cast<std::size_t>(4 * p.slots * p.ObsDim());
    EXPECT_EQ(std::vector<float>(six[u].obs.begin() + first_tail, six[u].obs.end()), tail[u].obs);
  }
}

// Sync mode consumes batch v at version v: with sync_lag 0 a trajectory of batch v + 1 cannot
// have been played yet ("future"); with sync_lag 1 it is the pipelined next batch and is taken.
TEST(SyncBatches, OneBatchAheadIsFutureAtLagZeroAndTakenAtLagOne) {
  for (const int lag : {0, 1}) {
    LearnerCore core(
        WithAlgorithm(SmallConfig("run { sync_lag: " + std::to_string(lag) + " }"), "ppo"));
    auto ahead = Rollout(core, 1);  // played with version 0: batch 1 while the core is at 0
    EXPECT_EQ(core.AddTrajectory(ahead[0]), lag == 0 ? "future" : "") << "lag " << lag;
    auto two_ahead = Rollout(core, 2);
    EXPECT_EQ(core.AddTrajectory(two_ahead[0]), "future") << "lag " << lag;
  }
}

// ppo.max_policy_lag L is the oldest data an update takes: at version 1 a trajectory played with
// version 0 (lag 1) is taken with L = 1 and stale with L = 0 (async, so no batch rule applies).
TEST(AsyncTrajectories, ALagOfExactlyMaxPolicyLagIsTaken) {
  for (const int max_lag : {1, 0}) {
    LearnerCore core(WithAlgorithm(
        SmallConfig("run { sync: false } ppo { max_policy_lag: " + std::to_string(max_lag) + " }"),
        "ppo"));
    const std::vector<Trajectory> old = Rollout(core, 0);  // version 0
    ASSERT_FALSE(testing::Round(core, 0).empty());
    ASSERT_EQ(core.version(0), 1);
    EXPECT_EQ(core.AddTrajectory(old[0]), max_lag == 1 ? "" : "stale") << "L = " << max_lag;
  }
}

// An update's episode figures are per world episode: the N UAVs' figures of one episode add up,
// then average over the round's episodes. Offloads 10 u + r for UAV u and replica r (4 UAVs x 2
// replicas): 124 in all over 2 world episodes, a mean of 62.
TEST(RoundFigures, EpisodeMeansAreSumsOverUavsPerWorldEpisode) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  std::vector<Trajectory> batch = Rollout(core, 0);
  ASSERT_EQ(batch.size(), 4u);
  for (int u = 0; u < 4; ++u) {
    ASSERT_EQ(batch[u].replicas, 2);
    for (int r = 0; r < 2; ++r) batch[u].episode[r * kNumEpisodeFields + kOffloads] = 10 * u + r;
  }
  for (Trajectory& t : batch) ASSERT_EQ(core.AddTrajectory(std::move(t)), "");
  ASSERT_FALSE(core.UpdateReady().empty());
  EXPECT_DOUBLE_EQ(core.last_episode_means()[kOffloads], 62.0);
}

}  // namespace
}  // namespace uavmec::rl
