// Update rules of the learners pinned by hand values or by what an update must not depend on:
// the flight log-std's entropy bonus and floor, advantage normalisation per minibatch, the
// discriminator's clipped flight input, MAPPO's joint normaliser count, DDPG's terminal targets,
// MADDPG's per-agent rewards, episodes/s after a resume, and the Expert's sample count.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "nn/normalizer.h"
#include "rl/expert_buffer.h"
#include "rl/gail.h"
#include "rl/metrics.h"
#include "rl/ppo.h"
#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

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

std::vector<float> Copy(nn::Span<const float> s) { return {s.begin(), s.end()}; }

// The flight entropy bonus c H, dH/dlog_std = 1, widens the Gaussian. With c = 1000 it outweighs
// the surrogate, every step's clipped gradient on log_std has the same sign, and Adam moves each
// log_std by just under lr a step: 2 epochs x 2 minibatches x 5e-4 = 2e-3 in all.
TEST(PpoUpdate, FlightEntropyBonusRaisesTheLogStdByAboutLrPerStep) {
  const config::RunConfig cfg =
      SmallConfig("ppo { entropy_coef_flight: 1000 target_kl: 0 epochs: 2 minibatches: 2 }");
  const Trajectory t = UavZeroBatch(cfg);
  PpoAgent agent = MakeAgent(cfg);
  PpoStats stats;
  agent.BeginUpdate({&t}, &stats);
  agent.EstimateValues();
  agent.ComputeAdvantages(&stats);
  agent.Epochs(&stats);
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
  agent.BeginUpdate({&t}, &stats);
  agent.EstimateValues();
  agent.ComputeAdvantages(&stats);
  agent.Epochs(&stats);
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
  ExpertSamples s;
  s.obs_dim = obs_dim;
  s.alloc_dim = alloc_dim;
  s.count = n;
  s.obs.assign(obs.data(), obs.data() + obs.size());
  s.flight.assign(n * kFlightDim, 0.5f);
  s.alloc.assign(n * alloc_dim, 1.0f / alloc_dim);
  ASSERT_EQ(expert.Add(s), 0);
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

// DDPG's target is y = scale r + gamma (1 - done) Q'(o', mu'(o')): with one-slot episodes every
// transition is terminal, so the target networks cannot reach the update. Two learners that
// differ only in their target critic must end the update with the same online networks.
TEST(DdpgUpdate, TerminalTransitionsDoNotBootstrapFromTheTargetCritic) {
  const config::RunConfig cfg =
      WithAlgorithm(SmallConfig("scenario { slots: 1 } run { replicas: 8 } ppo { minibatches: 1 } "
                                "exploration { warmup_transitions: 0 } "
                                "ddpg { minibatch: 4 gradient_steps_ratio: 0.5 }"),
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

// MADDPG's critic a regresses on UAV a's own reward: changing UAV 1's rewards changes agent 1's
// critic and leaves agent 0's networks exactly as they were. One gradient step (0.05 x 12
// transitions rounds to 1): from a second step on, agent 0's target would see agent 1's target
// actor, which has learned from UAV 1's rewards by then.
TEST(MaddpgUpdate, EachCriticLearnsFromItsOwnUavsReward) {
  const config::RunConfig cfg =
      WithAlgorithm(SmallConfig("exploration { warmup_transitions: 0 } "
                                "ddpg { minibatch: 8 gradient_steps_ratio: 0.05 }"),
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

}  // namespace
}  // namespace uavmec::rl
