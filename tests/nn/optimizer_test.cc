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

}  // namespace
}  // namespace uavmec::nn
