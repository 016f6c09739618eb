// The DPPOIL variants of issue 9 (docs/learning.md, "DPPOIL variants"): the logit reward, the
// mask of the allocation components no SD can use, and the intrinsic reward normalised against
// the extrinsic one, each pinned by values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "config/config.h"
#include "rl/gail.h"
#include "rl_test_util.h"
#include "sim/layout.h"
#include "sim/world.h"

namespace uavmec::rl {
namespace {

constexpr int kK = 10, kS = 4, kObsDim = 3 + 7 * kK + 3 * 3;  // the paper scenario's layout

// A raw observation whose first `flags.size()` SDs carry the given connected flags.
Eigen::VectorXf ObsWithFlags(const std::vector<int>& flags) {
  Eigen::VectorXf o = Eigen::VectorXf::Constant(kObsDim, 0.25f);
  for (int k = 0; k < kK; ++k) o[3 + 7 * k + 5] = k < static_cast<int>(flags.size()) ? flags[k] : 0;
  return o;
}

TEST(GailVariants, LogitRewardIsLogDMinusLogOneMinusD) {
  // D = 0.8: log 0.8 - log 0.2 = log 4, and the logit of 0.8 is log 4 too.
  const double logit = std::log(0.8 / 0.2);
  EXPECT_NEAR(IntrinsicReward(logit, config::REWARD_LOGIT, -10), std::log(4.0), 1e-12);
  EXPECT_NEAR(IntrinsicReward(logit, config::REWARD_LOGIT, -10), std::log(0.8) - std::log(1 - 0.8),
              1e-12);
  EXPECT_NEAR(IntrinsicReward(-logit, config::REWARD_LOGIT, -10), -std::log(4.0), 1e-12);
  // Clipped to [clip, -clip] on both sides.
  EXPECT_EQ(IntrinsicReward(30.0, config::REWARD_LOGIT, -10), 10.0);
  EXPECT_EQ(IntrinsicReward(-30.0, config::REWARD_LOGIT, -10), -10.0);
  EXPECT_EQ(IntrinsicReward(-3.0, config::REWARD_LOGIT, -2), -2.0);
}

TEST(GailVariants, ConnectedCountIsTheLeadingRunOfFlagsCappedAtS) {
  EXPECT_EQ(ConnectedCount(ObsWithFlags({}).data(), kK, kS), 0);
  EXPECT_EQ(ConnectedCount(ObsWithFlags({1, 1}).data(), kK, kS), 2);
  EXPECT_EQ(ConnectedCount(ObsWithFlags({1, 0, 1}).data(), kK, kS), 1);
  EXPECT_EQ(ConnectedCount(ObsWithFlags({1, 1, 1, 1, 1, 1}).data(), kK, kS), kS);
}

TEST(GailVariants, MaskZeroesExactlyTheComponentsBeyondTheConnectedCountAndIdle) {
  Eigen::MatrixXf obs(kObsDim, 3);
  obs.col(0) = ObsWithFlags({1, 1});              // 2 connected
  obs.col(1) = ObsWithFlags({});                  // none
  obs.col(2) = ObsWithFlags({1, 1, 1, 1, 1, 1});  // S connected
  Eigen::MatrixXf alloc(kS + 1, 3);
  alloc << 0.1f, 0.3f, 0.2f,  //
      0.2f, 0.1f, 0.2f,       //
      0.3f, 0.2f, 0.2f,       //
      0.15f, 0.2f, 0.2f,      //
      0.25f, 0.2f, 0.2f;      // idle
  MaskUnusedAlloc(obs, kK, alloc);
  Eigen::MatrixXf want(kS + 1, 3);
  want << 0.1f, 0, 0.2f,  //
      0.2f, 0, 0.2f,      //
      0, 0, 0.2f,         //
      0, 0, 0.2f,         //
      0, 0, 0;
  EXPECT_EQ(alloc, want);
}

TEST(GailVariants, ConnectedCountAgreesWithTheSimulator) {
  // The flag row the mask reads is where SubAreaBatch::Observe writes it.
  const config::RunConfig cfg = config::ParseConfig("");
  const sim::SimParams p = config::ToSimParams(cfg);
  const sim::Layout layout = sim::Layout::Generate(p);
  sim::World world(p, layout, 8);
  world.Reset(7, 0);
  world.Observe();
  int seen_nonzero = 0;
  for (int n = 0; n < world.num_uavs(); ++n) {
    for (int r = 0; r < world.replicas(); ++r) {
      const int c = ConnectedCount(world.obs(n) + r * p.ObsDim(), p.observed_sds, p.max_served);
      EXPECT_EQ(c, world.sub(n).NumConnected(r));
      seen_nonzero += c > 0;
    }
  }
  EXPECT_GT(seen_nonzero, 0);
}

TEST(GailVariants, StandardizeToScaleByHand) {
  // {1, 2, 3}: mean 2, population std sqrt(2/3), so 1 -> -sqrt(3/2) x scale.
  std::vector<double> r = {1, 2, 3};
  StandardizeToScale(2.0, &r);
  EXPECT_NEAR(r[0], -2.0 * std::sqrt(1.5), 1e-12);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(r[2], 2.0 * std::sqrt(1.5), 1e-12);
  std::vector<double> flat = {-1.5, -1.5};
  StandardizeToScale(3.0, &flat);
  EXPECT_EQ(flat, (std::vector<double>{0.0, 0.0}));
}

TEST(GailVariants, ConfigRefusesANegativeFractionAndAMaskWithoutFlags) {
  EXPECT_THROW(testing::SmallConfig("gail { intrinsic_fraction: -0.1 }"), std::exception);
  EXPECT_NO_THROW(
      testing::SmallConfig("gail { intrinsic_fraction: 0.2 mask_unused_alloc: true "
                           "reward_form: REWARD_LOGIT }"));
  const config::RunConfig few =
      testing::SmallConfig("gail { mask_unused_alloc: true } scenario { observed_sds: 3 }");
  Rng rng(1);
  const int obs_dim = config::ToSimParams(few).ObsDim();
  EXPECT_THROW(GailDiscriminator(few, obs_dim, kS + 1, rng), std::invalid_argument);
}

// One discriminator step on a fixed batch, then r_I added to `reward`; the agent's allocation
// is `agent_alloc`, the expert's the Expert's own smoothing value everywhere.
struct Shaped {
  std::vector<float> reward;
  double mean_r_i;
};
Shaped TrainAndShape(const std::string& gail, const Eigen::MatrixXf& agent_alloc,
                     const std::vector<float>& reward) {
  const config::RunConfig cfg = testing::SmallConfig(gail);
  const int n = static_cast<int>(agent_alloc.cols());
  Eigen::MatrixXf obs(kObsDim, n);
  for (int i = 0; i < n; ++i) obs.col(i) = ObsWithFlags(std::vector<int>(i % 3, 1));
  ExpertSamples s;
  s.obs_dim = kObsDim;
  s.flight_dim = kFlightDim;
  s.alloc_dim = kS + 1;
  s.count = n;
  for (int i = 0; i < n; ++i) {
    s.obs.insert(s.obs.end(), obs.col(i).data(), obs.col(i).data() + kObsDim);
    s.flight.push_back(0.5f);
    s.flight.push_back(-0.5f);
    for (int j = 0; j <= kS; ++j) s.alloc.push_back(1.0f / (kS + 1));
  }
  ExpertBuffer expert(kObsDim, kS + 1, n);
  expert.Add(s);
  nn::RunningMeanStd norm(kObsDim);
  Rng rng(5);
  GailDiscriminator disc(cfg, kObsDim, kS + 1, rng);
  Eigen::MatrixXf obs_n;
  norm.Normalize(obs, &obs_n);
  const Eigen::MatrixXf flight = Eigen::MatrixXf::Zero(kFlightDim, n);
  disc.Train(obs, obs_n, flight, agent_alloc, expert, norm, rng);
  Eigen::RowVectorXf r = Eigen::Map<const Eigen::RowVectorXf>(reward.data(), n);
  Shaped out;
  out.mean_r_i = disc.AddIntrinsicReward(1.0, &r);
  out.reward.assign(r.data(), r.data() + n);
  return out;
}

TEST(GailVariants, WithTheMaskDIgnoresTheComponentsNoSdCanUse) {
  constexpr int n = 12;
  Eigen::MatrixXf a = Eigen::MatrixXf::Constant(kS + 1, n, 0.2f);
  Eigen::MatrixXf b = a;
  // Differ only beyond each column's connected count (i % 3) and on idle.
  for (int i = 0; i < n; ++i) b.col(i).tail(kS + 1 - i % 3).setConstant(0.01f * (i + 1));
  const std::vector<float> r_e(n, 100.0f);
  const Shaped ma = TrainAndShape("gail { mask_unused_alloc: true }", a, r_e);
  const Shaped mb = TrainAndShape("gail { mask_unused_alloc: true }", b, r_e);
  EXPECT_EQ(ma.reward, mb.reward);
  const Shaped ua = TrainAndShape("", a, r_e);
  const Shaped ub = TrainAndShape("", b, r_e);
  EXPECT_NE(ua.reward, ub.reward);  // without it they do count
}

TEST(GailVariants, NormalisedIntrinsicRewardHasTheStatedShareOfTheExtrinsicScale) {
  constexpr int n = 12;
  Eigen::MatrixXf a(kS + 1, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= kS; ++j) a(j, i) = 0.05f + 0.02f * ((i * 7 + j * 3) % 11);
  }
  std::vector<float> r_e(n);
  for (int i = 0; i < n; ++i) r_e[i] = (i % 2 ? -1.0f : 1.0f) * (50.0f + 10.0f * i);
  const double mean_abs = std::accumulate(r_e.begin(), r_e.end(), 0.0,
                                          [](double s, float x) { return s + std::abs(x); }) /
                          n;  // 50 + 10 x 5.5 = 105
  ASSERT_NEAR(mean_abs, 105.0, 1e-9);
  const Shaped raw = TrainAndShape("", a, r_e);
  const Shaped norm = TrainAndShape("gail { intrinsic_fraction: 0.25 }", a, r_e);
  EXPECT_EQ(raw.mean_r_i, norm.mean_r_i);  // the logged figure stays the raw mean r_I
  double mean = 0, var = 0;
  std::vector<double> added(n);
  for (int i = 0; i < n; ++i) added[i] = norm.reward[i] - r_e[i];
  for (double x : added) mean += x / n;
  for (double x : added) var += (x - mean) * (x - mean) / n;
  EXPECT_NEAR(mean, 0.0, 1e-4);
  EXPECT_NEAR(std::sqrt(var), 0.25 * 105.0, 1e-3);  // alpha 1 x 0.25 x mean |r_E|
}

}  // namespace
}  // namespace uavmec::rl
