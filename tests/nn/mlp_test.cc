#include "nn/mlp.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "base/rng.h"
#include "gradient_check.h"
#include "nn/init.h"

namespace uavmec::nn {
namespace {

using testing::kMaxRelativeError;
using testing::MaxRelativeError;
using testing::NumericGradient;

Eigen::MatrixXd RandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng& rng, double scale = 1.0) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = scale * rng.Normal();
  }
  return m;
}

// Orthogonal weights and biases both perturbed, so the gradients are checked at a generic point
// (an orthogonal 1 x n head alone has ||dy/dx|| = 1 exactly, where the penalty is flat).
Mlp<double> RandomNet(std::vector<int> sizes, std::uint64_t seed, double head_gain = 1.0) {
  Mlp<double> net(std::move(sizes));
  Rng rng(seed);
  net.InitOrthogonal(rng, head_gain);
  for (double& p : net.params()) p += 0.3 * rng.Normal();
  return net;
}

// Per-sample reference: h = tanh(W h + b) on hidden layers, linear head.
Eigen::VectorXd NaiveForward(const Mlp<double>& net, Eigen::VectorXd h) {
  for (int l = 0; l < net.num_layers(); ++l) {
    Eigen::VectorXd z = net.weight(l) * h + net.bias(l);
    h = l + 1 < net.num_layers() ? Eigen::VectorXd(z.array().tanh()) : z;
  }
  return h;
}

TEST(MlpTest, LayoutIsContiguousLayerByLayer) {
  Mlp<float> net({82, 64, 64, 2});
  ASSERT_EQ(net.num_layers(), 3);
  EXPECT_EQ(net.num_params(), std::size_t{82 * 64 + 64 + 64 * 64 + 64 + 64 * 2 + 2});
  std::size_t offset = 0;
  for (int l = 0; l < net.num_layers(); ++l) {
    const auto& s = net.layer_shapes()[l];
    EXPECT_EQ(s.weight_offset, offset);
    EXPECT_EQ(s.bias_offset, offset + std::size_t(s.in) * s.out);
    EXPECT_EQ(net.weight(l).data(), net.params().data() + s.weight_offset);
    EXPECT_EQ(net.bias(l).data(), net.params().data() + s.bias_offset);
    EXPECT_EQ(net.weight_grad(l).data(), net.grads().data() + s.weight_offset);
    offset = s.bias_offset + s.out;
  }
  EXPECT_EQ(offset, net.num_params());
  // Column-major weights: W(i, j) sits at weight_offset + j * out + i.
  net.weight(1)(3, 5) = 7.0f;
  EXPECT_EQ(net.params()[net.layer_shapes()[1].weight_offset + 5 * 64 + 3], 7.0f);
}

TEST(MlpTest, RejectsBadSizes) {
  EXPECT_THROW(Mlp<float>({3}), std::invalid_argument);
  EXPECT_THROW(Mlp<float>({3, 0, 2}), std::invalid_argument);
}

TEST(MlpTest, FlattenRoundTripReproducesTheNetwork) {
  Rng rng(1);
  Mlp<float> a({10, 16, 16, 3});
  a.InitOrthogonal(rng, 0.5);
  const std::vector<float> flat(a.params().begin(), a.params().end());
  Mlp<float> b({10, 16, 16, 3});
  std::copy(flat.begin(), flat.end(), b.params().begin());
  const Eigen::MatrixXf x = RandomMatrix(10, 7, rng).cast<float>();
  const Eigen::MatrixXf ya = a.Forward(x);
  const Eigen::MatrixXf yb = b.Forward(x);
  EXPECT_EQ((ya - yb).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_GT(ya.cwiseAbs().maxCoeff(), 0.0f);
  // And back: b's buffer is bit-identical to what was flattened.
  EXPECT_TRUE(std::equal(flat.begin(), flat.end(), b.params().begin()));
}

TEST(MlpTest, ForwardMatchesPerSampleReference) {
  const Mlp<double> ref = RandomNet({6, 9, 8, 4}, 2);
  Mlp<double> net = ref;
  Rng rng(3);
  const Eigen::MatrixXd x = RandomMatrix(6, 11, rng);
  const Eigen::MatrixXd y = net.Forward(x);
  ASSERT_EQ(y.rows(), 4);
  ASSERT_EQ(y.cols(), 11);
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    EXPECT_LT((y.col(i) - NaiveForward(ref, x.col(i))).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(MlpTest, ForwardOnColumnBlockMatchesFullBatch) {
  Mlp<float> net({8, 16, 2});
  Rng rng(4);
  net.InitOrthogonal(rng, 1.0);
  const Eigen::MatrixXf x = RandomMatrix(8, 40, rng).cast<float>();
  const Eigen::MatrixXf full = net.Forward(x);
  const Eigen::MatrixXf block = net.Forward(x.middleCols(10, 10));
  EXPECT_LT((block - full.middleCols(10, 10)).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(MlpTest, BuffersAreReusedAtOrBelowCapacity) {
  Mlp<float> net({8, 16, 2});
  Rng rng(5);
  net.InitOrthogonal(rng, 1.0);
  const Eigen::MatrixXf x = RandomMatrix(8, 64, rng).cast<float>();
  const float* first = net.Forward(x).data();
  EXPECT_EQ(net.Forward(x).data(), first);
  EXPECT_EQ(net.Forward(x.leftCols(16)).data(), first);  // smaller batch: same storage
}

TEST(MlpTest, FloatAgreesWithDouble) {
  const Mlp<double> d = RandomNet({12, 32, 32, 3}, 6);
  Mlp<float> f({12, 32, 32, 3});
  for (std::size_t i = 0; i < d.num_params(); ++i) f.params()[i] = float(d.params()[i]);
  Mlp<double> dd = d;
  Rng rng(7);
  const Eigen::MatrixXd x = RandomMatrix(12, 20, rng);
  const Eigen::MatrixXd yd = dd.Forward(x);
  const Eigen::MatrixXd yf = f.Forward(x.cast<float>()).cast<double>();
  EXPECT_LT((yd - yf).cwiseAbs().maxCoeff(), 1e-5);
}

// L = sum(c .* y) + 0.5 |y|^2, so dL/dy = c + y: a loss with curvature at a generic point.
double Loss(Mlp<double>& net, const Eigen::MatrixXd& x, const Eigen::MatrixXd& c) {
  const Eigen::MatrixXd y = net.Forward(x);
  return (c.array() * y.array()).sum() + 0.5 * y.squaredNorm();
}

class MlpGradientTest : public ::testing::TestWithParam<std::vector<int>> {};

TEST_P(MlpGradientTest, BackwardMatchesFiniteDifferences) {
  Mlp<double> net = RandomNet(GetParam(), 8);
  Rng rng(9);
  Eigen::MatrixXd x = RandomMatrix(net.input_dim(), 5, rng);
  const Eigen::MatrixXd c = RandomMatrix(net.output_dim(), 5, rng);

  net.ZeroGrad();
  const Eigen::MatrixXd dy = c + Eigen::MatrixXd(net.Forward(x));
  Eigen::MatrixXd dx;
  net.Backward(x, dy, &dx);
  const std::vector<double> analytic(net.grads().begin(), net.grads().end());

  const auto numeric_params =
      NumericGradient(net.params().data(), net.num_params(), [&] { return Loss(net, x, c); });
  EXPECT_LT(MaxRelativeError(analytic.data(), numeric_params), kMaxRelativeError);
  EXPECT_GT(Eigen::Map<const Eigen::VectorXd>(analytic.data(), analytic.size()).norm(), 1e-3);

  const auto numeric_x =
      NumericGradient(x.data(), std::size_t(x.size()), [&] { return Loss(net, x, c); });
  ASSERT_EQ(dx.rows(), x.rows());
  ASSERT_EQ(dx.cols(), x.cols());
  EXPECT_LT(MaxRelativeError(dx.data(), numeric_x), kMaxRelativeError);
}

TEST_P(MlpGradientTest, GradientPenaltyMatchesFiniteDifferences) {
  std::vector<int> sizes = GetParam();
  sizes.back() = 1;  // the penalty is defined for a scalar output (a discriminator logit)
  Mlp<double> net = RandomNet(sizes, 10);
  Rng rng(11);
  Eigen::MatrixXd x = RandomMatrix(net.input_dim(), 6, rng);

  // Input gradient against finite differences of y_i w.r.t. x_i.
  const Eigen::MatrixXd g = net.InputGradient(x);
  const auto numeric_g = NumericGradient(x.data(), std::size_t(x.size()), [&] {
    return Eigen::MatrixXd(net.Forward(x)).sum();  // y_i depends on x_i only
  });
  EXPECT_LT(MaxRelativeError(g.data(), numeric_g), kMaxRelativeError);

  for (double target : {1.0, 0.0}) {
    net.ZeroGrad();
    const double p = net.AccumulateGradientPenalty(x, 10.0, target);
    // P recomputed directly from g.
    const Eigen::MatrixXd g_now = net.InputGradient(x);
    double expect_p = 0.0;
    for (Eigen::Index i = 0; i < g_now.cols(); ++i) {
      expect_p += std::pow(g_now.col(i).norm() - target, 2);
    }
    expect_p *= 10.0 / g_now.cols();
    EXPECT_NEAR(p, expect_p, 1e-12 * (1 + expect_p));

    const std::vector<double> analytic(net.grads().begin(), net.grads().end());
    Mlp<double> probe = net;
    const auto numeric = NumericGradient(probe.params().data(), probe.num_params(), [&] {
      return probe.AccumulateGradientPenalty(x, 10.0, target);
    });
    EXPECT_LT(MaxRelativeError(analytic.data(), numeric), kMaxRelativeError) << "target " << target;
    EXPECT_GT(Eigen::Map<const Eigen::VectorXd>(analytic.data(), analytic.size()).norm(), 1e-3);
  }
}

// A band of input rows, the parameter gradients untouched: the numeric dL/dx of those rows.
TEST_P(MlpGradientTest, BackwardToInputGivesTheRowsOfTheInputGradientOnly) {
  Mlp<double> net = RandomNet(GetParam(), 14);
  Rng rng(15);
  Eigen::MatrixXd x = RandomMatrix(net.input_dim(), 5, rng);
  const Eigen::MatrixXd c = RandomMatrix(net.output_dim(), 5, rng);
  for (double& g : net.grads()) g = 0.5;
  const Eigen::MatrixXd dy = c + Eigen::MatrixXd(net.Forward(x));
  const Eigen::Index first = 1, count = net.input_dim() - 1;
  Eigen::MatrixXd dx;
  net.BackwardToInput(dy, first, count, &dx);
  for (double g : net.grads()) EXPECT_EQ(g, 0.5);
  const auto numeric_x =
      NumericGradient(x.data(), std::size_t(x.size()), [&] { return Loss(net, x, c); });
  const Eigen::MatrixXd numeric =
      Eigen::Map<const Eigen::MatrixXd>(numeric_x.data(), x.rows(), x.cols())
          .middleRows(first, count);
  ASSERT_EQ(dx.rows(), count);
  ASSERT_EQ(dx.cols(), x.cols());
  EXPECT_LT(MaxRelativeError(dx.data(),
                             std::vector<double>(numeric.data(), numeric.data() + numeric.size())),
            kMaxRelativeError);
}

INSTANTIATE_TEST_SUITE_P(Shapes, MlpGradientTest,
                         ::testing::Values(std::vector<int>{5, 7, 6, 3}, std::vector<int>{4, 6, 2},
                                           std::vector<int>{3, 2}));

TEST(MlpTest, BackwardAccumulates) {
  Mlp<double> net = RandomNet({4, 5, 2}, 12);
  Rng rng(13);
  const Eigen::MatrixXd x = RandomMatrix(4, 3, rng);
  const Eigen::MatrixXd dy = RandomMatrix(2, 3, rng);
  net.ZeroGrad();
  net.Forward(x);
  net.Backward(x, dy);
  const Eigen::VectorXd once = AsConstVector(net.grads());
  net.Backward(x, dy);
  EXPECT_LT((AsConstVector(net.grads()) - 2.0 * once).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(once.norm(), 0.0);
  net.ZeroGrad();
  EXPECT_EQ(AsConstVector(net.grads()).cwiseAbs().maxCoeff(), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Orthogonal initialisation

TEST(OrthogonalInitTest, WideMatrixHasOrthonormalRowsTimesGain) {
  Rng rng(14);
  Eigen::MatrixXd w(64, 82);
  OrthogonalInit<double>(w, kHiddenGain, rng);
  const Eigen::MatrixXd wwt = w * w.transpose();
  EXPECT_LT((wwt - 2.0 * Eigen::MatrixXd::Identity(64, 64)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(OrthogonalInitTest, TallMatrixHasOrthonormalColumnsTimesGain) {
  Rng rng(15);
  Eigen::MatrixXd w(100, 30);
  OrthogonalInit<double>(w, 0.01, rng);
  const Eigen::MatrixXd wtw = w.transpose() * w;
  EXPECT_LT((wtw - 1e-4 * Eigen::MatrixXd::Identity(30, 30)).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(OrthogonalInitTest, SignConventionMakesRDiagonalPositive) {
  // Q is sign-corrected so that A = Q R with R's diagonal positive: R = Q^T A, where A is the
  // Gaussian matrix the initialiser drew (reproduced from the same seed, drawn column-major).
  for (auto [rows, cols] : {std::pair{20, 8}, std::pair{8, 20}}) {
    Rng rng(16);
    Eigen::MatrixXd w(rows, cols);
    OrthogonalInit<double>(w, 1.0, rng);
    Rng replay(16);
    Eigen::MatrixXd a = RandomMatrix(rows, cols, replay);
    Eigen::MatrixXd q = w;
    if (rows < cols) {  // torch factors the transpose of a wide matrix
      a.transposeInPlace();
      q.transposeInPlace();
    }
    const Eigen::MatrixXd r = q.transpose() * a;
    for (Eigen::Index j = 0; j < r.cols(); ++j) {
      EXPECT_GT(r(j, j), 0.0);
      for (Eigen::Index i = j + 1; i < r.rows(); ++i) EXPECT_NEAR(r(i, j), 0.0, 1e-10);
    }
  }
}

TEST(OrthogonalInitTest, MlpInitUsesHeadGainAndZeroBiases) {
  Rng rng(17);
  Mlp<float> net({82, 64, 64, 2});
  AsVector(net.params()).setConstant(1.0f);
  net.InitOrthogonal(rng, kPolicyHeadGain);
  for (int l = 0; l < net.num_layers(); ++l) {
    EXPECT_EQ(net.bias(l).cwiseAbs().maxCoeff(), 0.0f);
  }
  const Eigen::MatrixXf w0 = net.weight(0);  // 64 x 82, wide
  EXPECT_LT((w0 * w0.transpose() - 2.0f * Eigen::MatrixXf::Identity(64, 64)).cwiseAbs().maxCoeff(),
            1e-5f);
  const Eigen::MatrixXf w1 = net.weight(1);  // square
  EXPECT_LT((w1.transpose() * w1 - 2.0f * Eigen::MatrixXf::Identity(64, 64)).cwiseAbs().maxCoeff(),
            1e-5f);
  const Eigen::MatrixXf head = net.weight(2);  // 2 x 64
  EXPECT_LT(
      (head * head.transpose() - 1e-4f * Eigen::MatrixXf::Identity(2, 2)).cwiseAbs().maxCoeff(),
      1e-8f);
}

TEST(OrthogonalInitTest, SeedsGiveDifferentDraws) {
  Rng a(18), b(19);
  Eigen::MatrixXd wa(16, 16), wb(16, 16);
  OrthogonalInit<double>(wa, 1.0, a);
  OrthogonalInit<double>(wb, 1.0, b);
  EXPECT_GT((wa - wb).cwiseAbs().maxCoeff(), 1e-3);
}

}  // namespace
}  // namespace uavmec::nn
