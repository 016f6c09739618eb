#include "nn/optimizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace uavmec::nn {
namespace {

TEST(AdamTest, TwoStepsMatchHandComputation) {
  // lr 5e-4, betas 0.9/0.999, eps 1e-5 (the defaults), p0 = (1, -2), g1 = (0.5, -3),
  // g2 = (-0.25, 1e-3).
  // Step 1: m = 0.1 g1, v = 0.001 g1^2; the bias corrections undo the factors, so
  //   p1 = p0 - lr g1 / (|g1| + eps) = (0.9995000099998, -1.999500001666661).
  // Step 2: m = (0.02, -0.2699), v = (3.1225e-4, 8.991001e-3), 1 - b1^2 = 0.19,
  //   1 - b2^2 = 0.001999, p2 = p1 - lr (m / 0.19) / (sqrt(v / 0.001999) + eps)
  //   = (0.9993668448493169, -1.999165098222224).
  Adam<double> adam(2);
  std::vector<double> p = {1.0, -2.0};
  std::vector<double> g = {0.5, -3.0};
  adam.Step({p.data(), 2}, {g.data(), 2});
  EXPECT_NEAR(p[0], 0.9995000099998, 1e-15);
  EXPECT_NEAR(p[1], -1.999500001666661, 1e-15);
  EXPECT_EQ(adam.step_count(), 1);
  g = {-0.25, 1e-3};
  adam.Step({p.data(), 2}, {g.data(), 2});
  EXPECT_NEAR(p[0], 0.9993668448493169, 1e-15);
  EXPECT_NEAR(p[1], -1.999165098222224, 1e-15);
  EXPECT_NEAR(adam.first_moment()[0], 0.02, 1e-15);
  EXPECT_NEAR(adam.first_moment()[1], -0.2699, 1e-15);
  EXPECT_NEAR(adam.second_moment()[0], 3.1225e-4, 1e-15);
  EXPECT_NEAR(adam.second_moment()[1], 8.991001e-3, 1e-15);
  EXPECT_EQ(adam.step_count(), 2);
}

TEST(AdamTest, FloatTracksDouble) {
  Adam<float> af(3);
  Adam<double> ad(3);
  std::vector<float> pf = {0.1f, 0.2f, -0.3f};
  std::vector<double> pd = {0.1, 0.2, -0.3};
  for (int t = 0; t < 50; ++t) {
    const std::vector<double> gd = {std::sin(t * 1.0), 0.01 * t, -1.0};
    const std::vector<float> gf(gd.begin(), gd.end());
    af.Step({pf.data(), 3}, {gf.data(), 3});
    ad.Step({pd.data(), 3}, {gd.data(), 3});
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(pf[i], pd[i], 1e-6);
  EXPECT_NEAR(pd[2], -0.3 + 50 * 5e-4, 1e-6);  // constant gradient: a step of lr each time
}

TEST(AdamTest, RestoredStateContinuesIdentically) {
  Adam<float> a(4);
  std::vector<float> p = {1, 2, 3, 4};
  const std::vector<float> g1 = {0.1f, -0.2f, 0.3f, 0.0f};
  const std::vector<float> g2 = {-0.4f, 0.5f, 0.1f, 0.2f};
  a.Step({p.data(), 4}, {g1.data(), 4});
  a.Step({p.data(), 4}, {g2.data(), 4});
  // Checkpoint a and its parameters, take one more step; restore into a fresh optimiser.
  Adam<float> b(4);
  std::copy(a.first_moment().begin(), a.first_moment().end(), b.first_moment().begin());
  std::copy(a.second_moment().begin(), a.second_moment().end(), b.second_moment().begin());
  b.set_step_count(a.step_count());
  std::vector<float> q = p;
  a.Step({p.data(), 4}, {g1.data(), 4});
  b.Step({q.data(), 4}, {g1.data(), 4});
  EXPECT_EQ(p, q);
  // Without the step count the bias correction differs, so the checkpoint must carry it.
  Adam<float> c(4);
  std::copy(b.first_moment().begin(), b.first_moment().end(), c.first_moment().begin());
  std::copy(b.second_moment().begin(), b.second_moment().end(), c.second_moment().begin());
  std::vector<float> r = p, s = p;
  b.Step({r.data(), 4}, {g2.data(), 4});
  c.Step({s.data(), 4}, {g2.data(), 4});
  EXPECT_NE(r, s);
}

TEST(AdamTest, RejectsMismatchedBuffers) {
  Adam<float> a(3);
  std::vector<float> p(4), g(4);
  EXPECT_THROW(a.Step({p.data(), 4}, {g.data(), 4}), std::invalid_argument);
}

TEST(ClipGradNormTest, ScalesAllBuffersToMaxNorm) {
  std::vector<float> a = {3.0f, 0.0f};
  std::vector<float> b = {0.0f, 0.0f, 4.0f};
  const double norm =
      ClipGradNorm<float>({Span<float>(a.data(), 2), Span<float>(b.data(), 3)}, kMaxGradNorm);
  EXPECT_NEAR(norm, 5.0, 1e-6);
  // Scaled by 0.5 / (5 + 1e-6), direction kept.
  EXPECT_NEAR(a[0], 0.3f, 1e-6f);
  EXPECT_NEAR(b[2], 0.4f, 1e-6f);
  EXPECT_NEAR(GlobalNorm<float>({Span<const float>(a.data(), 2), Span<const float>(b.data(), 3)}),
              0.5, 1e-6);
}

TEST(ClipGradNormTest, LeavesSmallGradientsAlone) {
  std::vector<double> a = {0.1, -0.2};
  const double norm = ClipGradNorm<double>({Span<double>(a.data(), 2)}, 0.5);
  EXPECT_NEAR(norm, std::sqrt(0.05), 1e-15);
  EXPECT_EQ(a[0], 0.1);
  EXPECT_EQ(a[1], -0.2);
}

// Three steps at lr 0.1, betas 0.5 / 0.75, eps 0.1 (none a default, and eps large enough that
// where it is added shows), p0 = (1, -2), g1 = (1, -0.2), g2 = (-0.5, -0.2), g3 = (0.25, 0.4).
// Bias corrections 1 - b1^t = 0.5, 0.75, 0.875 and 1 - b2^t = 0.25, 0.4375, 0.578125.
//   t = 1: m = (0.5, -0.1), v = (0.25, 0.01); m^ = (1, -0.2), v^ = (1, 0.04);
//          p = (1 - 0.1 x 1 / (1 + 0.1), -2 + 0.1 x 0.2 / (0.2 + 0.1)) = (10/11, -1.93333...).
//   t = 2: m = (0, -0.15), v = (0.25, 0.0175); m^ = (0, -0.2), v^ = (0.5714, 0.04);
//          p = (10/11, -1.86666...): a zero first moment does not move p.
//   t = 3: m = (0.125, 0.125), v = (0.203125, 0.053125); m^ = (1/7, 1/7),
//          v^ = (13/37, 0.0918919); p = p - 0.1 (1/7) / (sqrt(v^) + 0.1)
//          = (0.8884691330480844, -1.9021030641878735).
template <typename Scalar>
void ThreeHandSteps(double tol) {
  AdamOptions opt;
  opt.lr = 0.1;
  opt.beta1 = 0.5;
  opt.beta2 = 0.75;
  opt.epsilon = 0.1;
  Adam<Scalar> adam(2, opt);
  std::vector<Scalar> p = {1, -2};
  const Scalar grads[3][2] = {{1, Scalar(-0.2)}, {Scalar(-0.5), Scalar(-0.2)}, {0.25, 0.4}};
  const double want_p[3][2] = {{10.0 / 11.0, -1.9333333333333333},
                               {10.0 / 11.0, -1.8666666666666667},
                               {0.8884691330480844, -1.9021030641878735}};
  const double want_m[3][2] = {{0.5, -0.1}, {0.0, -0.15}, {0.125, 0.125}};
  const double want_v[3][2] = {{0.25, 0.01}, {0.25, 0.0175}, {0.203125, 0.053125}};
  for (int t = 0; t < 3; ++t) {
    adam.Step({p.data(), 2}, {grads[t], 2});
    EXPECT_EQ(adam.step_count(), t + 1);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(p[i], want_p[t][i], tol) << "step " << t + 1 << " param " << i;
      EXPECT_NEAR(adam.first_moment()[i], want_m[t][i], tol) << "step " << t + 1;
      EXPECT_NEAR(adam.second_moment()[i], want_v[t][i], tol) << "step " << t + 1;
    }
  }
}

TEST(AdamTest, ThreeStepsAtOtherHyperparametersMatchHandComputation) {
  ThreeHandSteps<double>(1e-15);
  ThreeHandSteps<float>(1e-6);
}

TEST(AdamTest, LearningRateChangeKeepsTheMoments) {
  // As above, but lr 0.05 for the third step: p3 = p2 - 0.05 (1/7) / (sqrt(v^) + 0.1)
  // = (0.8987800210694967, -1.8843848654272701).
  AdamOptions opt;
  opt.lr = 0.1;
  opt.beta1 = 0.5;
  opt.beta2 = 0.75;
  opt.epsilon = 0.1;
  Adam<double> adam(2, opt);
  std::vector<double> p = {1, -2};
  const double g[3][2] = {{1, -0.2}, {-0.5, -0.2}, {0.25, 0.4}};
  adam.Step({p.data(), 2}, {g[0], 2});
  adam.Step({p.data(), 2}, {g[1], 2});
  adam.set_lr(0.05);
  adam.Step({p.data(), 2}, {g[2], 2});
  EXPECT_NEAR(p[0], 0.8987800210694967, 1e-15);
  EXPECT_NEAR(p[1], -1.8843848654272701, 1e-15);
  // Reset forgets moments and step count: the next step is a first step again.
  adam.Reset();
  adam.set_lr(0.1);
  std::vector<double> q = {1, -2};
  adam.Step({q.data(), 2}, {g[0], 2});
  EXPECT_NEAR(q[0], 10.0 / 11.0, 1e-15);
  EXPECT_EQ(adam.step_count(), 1);
}

TEST(ClipGradNormTest, ScaleFactorIsMaxNormOverNormPlus1e6) {
  // Global norm of (3, 4) and (12) is 13; max 6.5 scales by 6.5 / (13 + 1e-6).
  std::vector<double> a = {3.0, 4.0};
  std::vector<double> b = {12.0};
  const double norm =
      ClipGradNorm<double>({Span<double>(a.data(), 2), Span<double>(b.data(), 1)}, 6.5);
  EXPECT_DOUBLE_EQ(norm, 13.0);
  EXPECT_NEAR(a[0], 1.499999884615393491, 1e-15);  // 19.5 / 13.000001
  EXPECT_NEAR(a[1], 1.999999846153857988, 1e-15);  // 26 / 13.000001
  EXPECT_NEAR(b[0], 5.999999538461573964, 1e-15);  // 78 / 13.000001
  // A norm equal to max_norm is still scaled, by 0.5 / 0.500001, as torch does.
  std::vector<double> c = {0.3, 0.4};
  EXPECT_DOUBLE_EQ(ClipGradNorm<double>({Span<double>(c.data(), 2)}, 0.5), 0.5);
  EXPECT_NEAR(c[0], 0.29999940000119999760, 1e-15);
  EXPECT_NEAR(c[1], 0.39999920000159999681, 1e-15);
}

TEST(ClipGradNormTest, NormSpansBlocksAndBuffersAndSurvivesFloatOverflow) {
  // 2500 + 1500 floats of 0.5 (more than one 1024-element block): norm 0.5 sqrt(4000) = 31.6228.
  std::vector<float> a(2500, 0.5f), b(1500, 0.5f);
  EXPECT_NEAR(GlobalNorm<float>(
                  {Span<const float>(a.data(), a.size()), Span<const float>(b.data(), b.size())}),
              31.62277660168379332, 1e-9);
  const double norm =
      ClipGradNorm<float>({Span<float>(a.data(), a.size()), Span<float>(b.data(), b.size())}, 1.0);
  EXPECT_NEAR(norm, 31.62277660168379332, 1e-9);
  EXPECT_NEAR(a[0], 0.5 / 31.62277660168379332, 1e-8);
  EXPECT_NEAR(b[1499], 0.5 / 31.62277660168379332, 1e-8);
  // |g|^2 overflows float (9e40 > 3.4e38): the norm is still 5e20 and the clip scales to 0.5.
  std::vector<float> big = {3e20f, 4e20f};
  const double big_norm = ClipGradNorm<float>({Span<float>(big.data(), 2)}, 0.5);
  EXPECT_NEAR(big_norm / 5e20, 1.0, 1e-6);
  EXPECT_NEAR(big[0], 0.3f, 1e-6f);
  EXPECT_NEAR(big[1], 0.4f, 1e-6f);
}

}  // namespace
}  // namespace uavmec::nn
