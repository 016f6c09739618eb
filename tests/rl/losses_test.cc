// Gradient checks (double, central differences, relative error < 1e-4) of the PPO surrogate, the
// value loss and the discriminator loss, each also chained through a network, and GAE against a
// hand computation.
#include "rl/losses.h"

#include <gtest/gtest.h>

#include "../nn/gradient_check.h"
#include "base/rng.h"
#include "nn/distributions.h"
#include "nn/mlp.h"
#include "rl/gail.h"
#include "rl/ppo_util.h"

namespace uavmec::rl {
namespace {

using nn::testing::kMaxRelativeError;
using nn::testing::MaxRelativeError;
using nn::testing::NumericGradient;
using RowD = Row<double>;

RowD RandomRow(Rng& rng, int n, double lo, double hi) {
  RowD r(n);
  for (int i = 0; i < n; ++i) r[i] = rng.Uniform(lo, hi);
  return r;
}

TEST(Gae, MatchesHandComputation) {
  // Two steps then done: A_1 = r_1 - V_1, A_0 = r_0 + g V_1 - V_0 + g l A_1.
  const double r[] = {1.0, 2.0, 5.0}, v[] = {0.5, 1.5, 0.0};
  const unsigned char done[] = {0, 1, 1};
  double a[3];
  GaeAdvantages<double>(r, v, done, 3, 0.9, 0.8, a);
  EXPECT_DOUBLE_EQ(a[1], 2.0 - 1.5);
  EXPECT_DOUBLE_EQ(a[0], 1.0 + 0.9 * 1.5 - 0.5 + 0.9 * 0.8 * a[1]);
  EXPECT_DOUBLE_EQ(a[2], 5.0);  // a new episode: nothing flows across the done
}

TEST(ClippedSurrogate, GradientMatchesFiniteDifferences) {
  Rng rng(3);
  const int n = 40;
  // Ratios spread over both sides of the clip range; keep them off the kinks at 1 +- eps.
  RowD logp_old = RandomRow(rng, n, -3, 0), adv = RandomRow(rng, n, -2, 2), logp = logp_old;
  for (int i = 0; i < n; ++i) {
    double log_ratio;
    do log_ratio = rng.Uniform(-0.5, 0.5);
    while (std::abs(std::exp(log_ratio) - 0.8) < 0.01 ||
           std::abs(std::exp(log_ratio) - 1.2) < 0.01);
    logp[i] += log_ratio;
  }
  RowD grad, scratch;
  const SurrogateStats st = ClippedSurrogate<double>(logp, logp_old, adv, 0.2, &grad);
  EXPECT_GT(st.clip_fraction, 0.2);
  EXPECT_LT(st.clip_fraction, 0.9);
  const auto numeric = NumericGradient(logp.data(), n, [&] {
    return ClippedSurrogate<double>(logp, logp_old, adv, 0.2, &scratch).loss;
  });
  EXPECT_LT(MaxRelativeError(grad, numeric), kMaxRelativeError);
}

TEST(ClippedSurrogate, ThroughTheGaussianPolicyNetwork) {
  Rng rng(5);
  const int n = 16, obs = 6;
  nn::Mlp<double> net({obs, 8, 8, 2});
  net.InitOrthogonal(rng, 0.5);
  Eigen::MatrixXd x = Eigen::MatrixXd::Random(obs, n), a = Eigen::MatrixXd::Random(2, n);
  Eigen::VectorXd log_std = Eigen::VectorXd::Constant(2, -0.3);
  RowD logp_old(n), adv = RandomRow(rng, n, -1, 1), logp, w, scratch;
  {
    const auto mean = net.Forward(x);
    nn::DiagGaussian<double>::LogProb(mean, log_std, a, &logp_old);
  }
  for (int i = 0; i < n; ++i) logp_old[i] += rng.Uniform(-0.1, 0.1);  // an older policy
  auto loss = [&] {
    const auto mean = net.Forward(x);
    nn::DiagGaussian<double>::LogProb(mean, log_std, a, &logp);
    return ClippedSurrogate<double>(logp, logp_old, adv, 0.2, &scratch).loss;
  };
  const auto mean = net.Forward(x);
  nn::DiagGaussian<double>::LogProb(mean, log_std, a, &logp);
  ClippedSurrogate<double>(logp, logp_old, adv, 0.2, &w);
  Eigen::MatrixXd dmean;
  Eigen::VectorXd dlog_std;
  nn::DiagGaussian<double>::LogProbGrad(mean, log_std, a, w, &dmean, &dlog_std);
  net.ZeroGrad();
  net.Backward(x, dmean);
  const auto params = net.params();
  const std::vector<double> analytic(net.grads().begin(), net.grads().end());
  EXPECT_LT(MaxRelativeError(analytic, NumericGradient(params.data(), params.size(), loss)),
            kMaxRelativeError);
  EXPECT_LT(MaxRelativeError(dlog_std, NumericGradient(log_std.data(), 2, loss)),
            kMaxRelativeError);
}

TEST(ValueLoss, GradientMatchesFiniteDifferencesThroughTheCritic) {
  Rng rng(7);
  const int n = 12, obs = 5;
  nn::Mlp<double> critic({obs, 8, 8, 1});
  critic.InitOrthogonal(rng, 1.0);
  Eigen::MatrixXd x = Eigen::MatrixXd::Random(obs, n);
  RowD target = RandomRow(rng, n, -2, 2), v, dv, scratch;
  auto loss = [&] {
    v = critic.Forward(x).row(0);
    return ValueLoss<double>(v, target, 0.5, &scratch);
  };
  v = critic.Forward(x).row(0);
  ValueLoss<double>(v, target, 0.5, &dv);
  EXPECT_LT(MaxRelativeError(
                dv, NumericGradient(v.data(), n,
                                    [&] { return ValueLoss<double>(v, target, 0.5, &scratch); })),
            kMaxRelativeError);
  critic.ZeroGrad();
  critic.Backward(x, dv);
  const std::vector<double> analytic(critic.grads().begin(), critic.grads().end());
  const auto p = critic.params();
  EXPECT_LT(MaxRelativeError(analytic, NumericGradient(p.data(), p.size(), loss)),
            kMaxRelativeError);
}

TEST(DiscriminatorLoss, GradientMatchesFiniteDifferencesAndLabelsExpertAsOne) {
  Rng rng(11);
  RowD le = RandomRow(rng, 10, -3, 3), la = RandomRow(rng, 10, -3, 3), de, da, s1, s2;
  const DiscriminatorStats st = DiscriminatorLoss<double>(le, la, &de, &da);
  auto loss = [&] { return DiscriminatorLoss<double>(le, la, &s1, &s2).loss; };
  EXPECT_LT(MaxRelativeError(de, NumericGradient(le.data(), 10, loss)), kMaxRelativeError);
  EXPECT_LT(MaxRelativeError(da, NumericGradient(la.data(), 10, loss)), kMaxRelativeError);
  // Expert = 1: raising an expert logit lowers the loss, raising an agent logit raises it.
  for (int i = 0; i < 10; ++i) {
    EXPECT_LT(de[i], 0.0);
    EXPECT_GT(da[i], 0.0);
  }
  // A perfect discriminator has accuracy 1 and a loss near 0.
  RowD good_e = RowD::Constant(4, 20.0), good_a = RowD::Constant(4, -20.0);
  const DiscriminatorStats perfect = DiscriminatorLoss<double>(good_e, good_a, &de, &da);
  EXPECT_DOUBLE_EQ(perfect.accuracy, 1.0);
  EXPECT_LT(perfect.loss, 1e-8);
  EXPECT_GT(st.loss, perfect.loss);
}

TEST(DiscriminatorLoss, ThroughTheDiscriminatorNetworkWithGradientPenalty) {
  Rng rng(13);
  const int n = 8, in = 7;
  nn::Mlp<double> disc({in, 8, 8, 1});
  disc.InitOrthogonal(rng, 1.0);
  Eigen::MatrixXd mix = Eigen::MatrixXd::Random(in, 2 * n), interp = Eigen::MatrixXd::Random(in, n);
  RowD logits, de, da, w(2 * n);
  auto loss = [&] {
    logits = disc.Forward(mix).row(0);
    RowD a, b;
    double l = DiscriminatorLoss<double>(logits.head(n), logits.tail(n), &a, &b).loss;
    // The penalty's value alone, from a throwaway copy of the network.
    nn::Mlp<double> copy = disc;
    return l + copy.AccumulateGradientPenalty(interp, 10.0);
  };
  disc.ZeroGrad();
  logits = disc.Forward(mix).row(0);
  DiscriminatorLoss<double>(logits.head(n), logits.tail(n), &de, &da);
  w << de, da;
  disc.Backward(mix, w);
  disc.AccumulateGradientPenalty(interp, 10.0);
  const std::vector<double> analytic(disc.grads().begin(), disc.grads().end());
  const auto p = disc.params();
  EXPECT_LT(MaxRelativeError(analytic, NumericGradient(p.data(), p.size(), loss)),
            kMaxRelativeError);
}

}  // namespace
}  // namespace uavmec::rl

namespace uavmec::rl {
namespace {

// One sample each side of the clip, eps = 0.2: L = -min(r A, clip(r, 0.8, 1.2) A), and its
// gradient -r A when the unclipped branch is the minimum, else 0.
TEST(ClippedSurrogate, ValuesOnEachSideOfTheClipByHand) {
  struct Case {
    double ratio, adv, loss, dlogp;
  };
  const Case cases[] = {
      {0.5, 2.0, -1.0, -1.0},  // below 1 - eps, A > 0: the unclipped branch is the pessimistic one
      {0.5, -2.0, 1.6, 0.0},   // below, A < 0: clipped at 0.8, no gradient
      {1.1, 2.0, -2.2, -2.2},  // inside
      {1.1, -2.0, 2.2, 2.2},  {1.5, 2.0, -2.4, 0.0},  // above 1 + eps, A > 0: clipped at 1.2
      {1.5, -2.0, 3.0, 3.0},                          // above, A < 0: unclipped
  };
  for (const Case& c : cases) {
    Row<double> logp(1), old(1), adv(1), dlogp;
    old[0] = -1.0;
    logp[0] = -1.0 + std::log(c.ratio);
    adv[0] = c.adv;
    const SurrogateStats s = ClippedSurrogate<double>(logp, old, adv, 0.2, &dlogp);
    EXPECT_NEAR(s.loss, c.loss, 1e-12) << "ratio " << c.ratio << " A " << c.adv;
    EXPECT_NEAR(dlogp[0], c.dlogp, 1e-12) << "ratio " << c.ratio << " A " << c.adv;
    EXPECT_NEAR(s.approx_kl, (c.ratio - 1) - std::log(c.ratio), 1e-12);
    EXPECT_EQ(s.clip_fraction, std::abs(c.ratio - 1) > 0.2 ? 1.0 : 0.0);
  }
}

// Two episodes of two steps in one stream, with a non-zero value after the first done: the done
// must cut both the bootstrap and the accumulation.
TEST(Gae, DoesNotBootstrapAcrossADone) {
  const double reward[] = {1, 2, 3, 4}, value[] = {0.5, 1.0, 2.0, 3.0};
  const unsigned char done[] = {0, 1, 0, 1};
  double adv[4];
  GaeAdvantages<double>(reward, value, done, 4, 0.9, 0.8, adv);
  // t=3: 4 - 3 = 1; t=2: 3 + 0.9 x 3 - 2 = 3.7, + 0.72 x 1 = 4.42;
  // t=1: 2 - 1 = 1 (done); t=0: 1 + 0.9 x 1 - 0.5 = 1.4, + 0.72 x 1 = 2.12.
  EXPECT_NEAR(adv[3], 1.0, 1e-12);
  EXPECT_NEAR(adv[2], 4.42, 1e-12);
  EXPECT_NEAR(adv[1], 1.0, 1e-12);
  EXPECT_NEAR(adv[0], 2.12, 1e-12);
}

// The discriminator's figures at logits worked out by hand: expert logits 0 and ln 3 (D = 1/2,
// 3/4), agent logits -ln 3 and 0 (D = 1/4, 1/2). Mean D per side: 5/8 and 3/8 (each over its
// own count); loss -(1/4)(ln 1/2 + ln 3/4 + ln 3/4 + ln 1/2) = ln(8/3) / 2; accuracy: ln 3 > 0
// and -ln 3 < 0 are right, the two zeros are not: 2 of 4.
TEST(DiscriminatorLoss, FiguresAtKnownLogitsByHand) {
  RowD expert(2), agent(2), de, da;
  expert << 0.0, std::log(3.0);
  agent << -std::log(3.0), 0.0;
  const DiscriminatorStats st = DiscriminatorLoss<double>(expert, agent, &de, &da);
  EXPECT_NEAR(st.expert_d, 0.625, 1e-12);
  EXPECT_NEAR(st.agent_d, 0.375, 1e-12);
  EXPECT_NEAR(st.loss, std::log(8.0 / 3.0) / 2, 1e-12);
  EXPECT_DOUBLE_EQ(st.accuracy, 0.5);
  // dL/dl = (D - 1) / 4 for an expert logit, D / 4 for an agent logit.
  EXPECT_NEAR(de[0], -0.125, 1e-12);
  EXPECT_NEAR(de[1], -0.0625, 1e-12);
  EXPECT_NEAR(da[0], 0.0625, 1e-12);
  EXPECT_NEAR(da[1], 0.125, 1e-12);
}

// 1 - Var(R - V) / Var(R): a critic off by a constant explains all of the returns' variance
// (the residual's variance is 0, though its mean square is 1); one that predicts nothing but the
// mean explains none, and one whose residuals are R / 2 explains 3/4.
TEST(ExplainedVariance, OneMinusTheResidualsVarianceOverTheReturnsByHand) {
  Eigen::RowVectorXf ret(4), off_by_one(4), flat(4), half(4);
  ret << 1, 2, 3, 4;  // Var = 1.25
  off_by_one << 0, 1, 2, 3;
  flat << 2.5f, 2.5f, 2.5f, 2.5f;
  half << 0.5f, 1, 1.5f, 2;  // residual R / 2: Var 0.3125
  EXPECT_DOUBLE_EQ(ExplainedVariance(ret, off_by_one), 1.0);
  EXPECT_DOUBLE_EQ(ExplainedVariance(ret, flat), 0.0);
  EXPECT_DOUBLE_EQ(ExplainedVariance(ret, half), 0.75);
  EXPECT_DOUBLE_EQ(ExplainedVariance(flat, ret), 0.0);  // constant returns: nothing to explain
}

TEST(IntrinsicReward, BothFormsAtKnownLogits) {
  const auto log_d = config::REWARD_LOG_D, neg = config::REWARD_NEG_LOG_ONE_MINUS_D;
  EXPECT_NEAR(IntrinsicReward(0.0, log_d, -10), std::log(0.5), 1e-12);  // D = 1/2
  EXPECT_NEAR(IntrinsicReward(0.0, neg, -10), -std::log(0.5), 1e-12);
  // D = sigmoid(2): log D = -log(1 + e^-2) = -0.126928; -log(1 - D) = log(1 + e^2) = 2.126928.
  EXPECT_NEAR(IntrinsicReward(2.0, log_d, -10), -0.1269280110429725, 1e-12);
  EXPECT_NEAR(IntrinsicReward(2.0, neg, -10), 2.1269280110429727, 1e-12);
  EXPECT_NEAR(IntrinsicReward(-2.0, log_d, -10), -2.1269280110429727, 1e-12);
  // The clips: log D below -10, -log(1 - D) above 10.
  EXPECT_EQ(IntrinsicReward(-20.0, log_d, -10), -10.0);
  EXPECT_EQ(IntrinsicReward(30.0, neg, -10), 10.0);
  EXPECT_NEAR(IntrinsicReward(-20.0, neg, -10), std::exp(-20.0), 1e-15);
}

}  // namespace
}  // namespace uavmec::rl
