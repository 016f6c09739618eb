#include "nn/distributions.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <boost/math/distributions/beta.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <vector>

#include "base/rng.h"
#include "gradient_check.h"

namespace uavmec::nn {
namespace {

using testing::kMaxRelativeError;
using testing::MaxRelativeError;
using testing::NumericGradient;

constexpr double kPi = 3.14159265358979323846;

Eigen::MatrixXd RandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng& rng, double scale = 1.0) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = scale * rng.Normal();
  }
  return m;
}

// z with softplus(z) + 1e-3 = alpha.
double InverseConcentration(double alpha) { return std::log(std::expm1(alpha - 1e-3)); }

// ---------------------------------------------------------------------------------------------
// DiagGaussian

TEST(DiagGaussianTest, LogProbMatchesProductOfNormalDensities) {
  Eigen::MatrixXd mean(2, 3);
  mean << 0.0, 1.0, -2.0, 0.5, -0.5, 3.0;
  Eigen::VectorXd log_std(2);
  log_std << std::log(0.5), std::log(2.0);
  Eigen::MatrixXd a(2, 3);
  a << 0.0, 1.3, -1.0, 0.5, 0.1, -1.0;
  Eigen::RowVectorXd logp;
  DiagGaussian<double>::LogProb(mean, log_std, a, &logp);
  for (int i = 0; i < 3; ++i) {
    double expect = 0.0;
    for (int d = 0; d < 2; ++d) {
      boost::math::normal_distribution<double> n(mean(d, i), std::exp(log_std(d)));
      expect += std::log(boost::math::pdf(n, a(d, i)));
    }
    EXPECT_NEAR(logp(i), expect, 1e-12);
  }
  // At the mean: -sum log sigma - D log(2 pi) / 2.
  DiagGaussian<double>::LogProb(mean, log_std, mean, &logp);
  EXPECT_NEAR(logp(0), -log_std.sum() - std::log(2 * kPi), 1e-12);
}

TEST(DiagGaussianTest, EntropyMatchesClosedForm) {
  Eigen::VectorXd log_std(3);
  log_std << -1.0, 0.0, 0.7;
  // H = log det(2 pi e Sigma) / 2
  const double det = std::exp(2.0 * log_std.sum());
  const double expect = 0.5 * std::log(std::pow(2 * kPi * std::exp(1.0), 3) * det);
  EXPECT_NEAR(DiagGaussian<double>::Entropy(log_std), expect, 1e-12);
}

TEST(DiagGaussianTest, SampleMomentsMatch) {
  const int n = 40000;
  Eigen::MatrixXd mean(2, n);
  mean.row(0).setConstant(1.5);
  mean.row(1).setConstant(-0.5);
  Eigen::VectorXd log_std(2);
  log_std << std::log(0.3), std::log(2.0);
  Rng rng(21);
  Eigen::MatrixXd a;
  DiagGaussian<double>::Sample(mean, log_std, rng, &a);
  const Eigen::VectorXd m = a.rowwise().mean();
  const Eigen::VectorXd sd = ((a.colwise() - m).rowwise().squaredNorm() / n).cwiseSqrt();
  EXPECT_NEAR(m(0), 1.5, 5 * 0.3 / std::sqrt(n));
  EXPECT_NEAR(m(1), -0.5, 5 * 2.0 / std::sqrt(n));
  EXPECT_NEAR(sd(0), 0.3, 0.01);
  EXPECT_NEAR(sd(1), 2.0, 0.05);
}

TEST(DiagGaussianTest, LogProbGradientMatchesFiniteDifferences) {
  Rng rng(22);
  Eigen::MatrixXd mean = RandomMatrix(3, 5, rng);
  Eigen::VectorXd log_std = RandomMatrix(3, 1, rng, 0.5);
  const Eigen::MatrixXd a = RandomMatrix(3, 5, rng, 1.5);
  const Eigen::RowVectorXd w = RandomMatrix(1, 5, rng);
  auto loss = [&] {
    Eigen::RowVectorXd logp;
    DiagGaussian<double>::LogProb(mean, log_std, a, &logp);
    return (w.array() * logp.array()).sum();
  };
  Eigen::MatrixXd dmean;
  Eigen::VectorXd dlog_std;
  DiagGaussian<double>::LogProbGrad(mean, log_std, a, w, &dmean, &dlog_std);
  const auto n_mean = NumericGradient(mean.data(), std::size_t(mean.size()), loss);
  const auto n_log_std = NumericGradient(log_std.data(), std::size_t(log_std.size()), loss);
  EXPECT_LT(MaxRelativeError(dmean.data(), n_mean), kMaxRelativeError);
  EXPECT_LT(MaxRelativeError(dlog_std.data(), n_log_std), kMaxRelativeError);
  EXPECT_GT(dmean.norm(), 1e-2);
  EXPECT_GT(dlog_std.norm(), 1e-2);
}

TEST(DiagGaussianTest, EntropyGradientMatchesFiniteDifferences) {
  Eigen::VectorXd log_std(2);
  log_std << -0.3, 0.4;
  Eigen::VectorXd grad;
  DiagGaussian<double>::EntropyGrad(log_std, 0.7, &grad);
  const auto numeric = NumericGradient(
      log_std.data(), 2, [&] { return 0.7 * DiagGaussian<double>::Entropy(log_std); });
  EXPECT_LT(MaxRelativeError(grad.data(), numeric), kMaxRelativeError);
}

// ---------------------------------------------------------------------------------------------
// Dirichlet

TEST(DirichletTest, SoftplusAndSigmoidAreStableAtTheExtremes) {
  EXPECT_DOUBLE_EQ(Softplus(800.0), 800.0);
  EXPECT_GT(Softplus(-800.0), -1.0);  // no NaN or -inf
  EXPECT_EQ(Softplus(-800.0), 0.0);
  EXPECT_NEAR(Softplus(0.3), std::log(1.0 + std::exp(0.3)), 1e-15);
  EXPECT_DOUBLE_EQ(Sigmoid(800.0), 1.0);
  EXPECT_EQ(Sigmoid(-800.0), 0.0);
  EXPECT_NEAR(Sigmoid(-0.4), 1.0 / (1.0 + std::exp(0.4)), 1e-15);
}

TEST(DirichletTest, CombinedLogProbEntropyMatchesSeparateCalls) {
  Rng rng(28);
  const Eigen::MatrixXd z = RandomMatrix(5, 6, rng);
  Eigen::MatrixXd x;
  Dirichlet<double>::Sample(z, rng, &x);
  Eigen::RowVectorXd logp, h, logp2, h2;
  Dirichlet<double>::LogProbEntropy(z, x, &logp, &h);
  Dirichlet<double>::LogProb(z, x, &logp2);
  Dirichlet<double>::Entropy(z, &h2);
  EXPECT_LT((logp - logp2).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((h - h2).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(
      Dirichlet<double>::Entropy(Eigen::MatrixXd::Zero(kMaxDirichletComponents + 1, 1), &h),
      std::invalid_argument);
}

TEST(DirichletTest, ConcentrationsAreSoftplusPlusOffset) {
  Eigen::MatrixXd z(3, 1);
  z << -40.0, 0.0, 40.0;
  Eigen::MatrixXd alpha;
  Dirichlet<double>::Concentrations(z, &alpha);
  EXPECT_NEAR(alpha(0), 1e-3, 1e-15);
  EXPECT_NEAR(alpha(1), std::log(2.0) + 1e-3, 1e-15);
  EXPECT_NEAR(alpha(2), 40.0 + 1e-3, 1e-12);
}

TEST(DirichletTest, UniformDensityIsGammaOfK) {
  // Dirichlet(1, ..., 1) is uniform on the simplex with density Gamma(K) = (K - 1)!.
  const int k = 5;
  Eigen::MatrixXd z = Eigen::MatrixXd::Constant(k, 2, InverseConcentration(1.0));
  Eigen::MatrixXd x(k, 2);
  x.col(0) << 0.2, 0.2, 0.2, 0.2, 0.2;
  x.col(1) << 0.05, 0.6, 0.1, 0.15, 0.1;
  Eigen::RowVectorXd logp;
  Dirichlet<double>::LogProb(z, x, &logp);
  EXPECT_NEAR(logp(0), std::log(24.0), 1e-10);
  EXPECT_NEAR(logp(1), std::log(24.0), 1e-10);
  // Its entropy is -log Gamma(K).
  Eigen::RowVectorXd h;
  Dirichlet<double>::Entropy(z, &h);
  EXPECT_NEAR(h(0), -std::log(24.0), 1e-10);
}

TEST(DirichletTest, TwoComponentsMatchBetaDensityAndEntropy) {
  Eigen::MatrixXd z(2, 1);
  z << InverseConcentration(2.0), InverseConcentration(3.0);
  boost::math::beta_distribution<double> beta(2.0, 3.0);
  Eigen::MatrixXd x(2, 1);
  Eigen::RowVectorXd logp;
  for (double p : {0.05, 0.3, 0.9}) {
    x << p, 1.0 - p;
    Dirichlet<double>::LogProb(z, x, &logp);
    EXPECT_NEAR(logp(0), std::log(boost::math::pdf(beta, p)), 1e-10) << p;
  }
  // Entropy against -int p log p by the midpoint rule (the integrand is smooth on [0, 1]).
  const int n = 200000;
  double integral = 0.0;
  for (int i = 0; i < n; ++i) {
    const double p = (i + 0.5) / n;
    const double f = boost::math::pdf(beta, p);
    integral -= f * std::log(f) / n;
  }
  Eigen::RowVectorXd h;
  Dirichlet<double>::Entropy(z, &h);
  EXPECT_NEAR(h(0), integral, 1e-7);
}

TEST(DirichletTest, EntropyMatchesMonteCarlo) {
  const int k = 4;
  const int n = 40000;
  Eigen::MatrixXd z(k, n);
  for (int i = 0; i < n; ++i) z.col(i) << 0.3, -1.0, 1.2, -0.2;
  Rng rng(23);
  Eigen::MatrixXd x;
  Dirichlet<double>::Sample(z, rng, &x);
  Eigen::RowVectorXd logp, h;
  Dirichlet<double>::LogProb(z, x, &logp);
  Dirichlet<double>::Entropy(z.leftCols(1), &h);
  const double mc = -logp.mean();
  const double sd = std::sqrt((logp.array() + mc).square().mean());
  EXPECT_NEAR(h(0), mc, 5 * sd / std::sqrt(n));
}

TEST(DirichletTest, MeanIsAlphaOverSum) {
  Eigen::MatrixXd z(3, 1);
  z << InverseConcentration(0.5), InverseConcentration(1.5), InverseConcentration(3.0);
  Eigen::MatrixXd mean;
  Dirichlet<double>::Mean(z, &mean);
  EXPECT_NEAR(mean(0), 0.1, 1e-12);
  EXPECT_NEAR(mean(1), 0.3, 1e-12);
  EXPECT_NEAR(mean(2), 0.6, 1e-12);
}

TEST(DirichletTest, SampleMeanConverges) {
  const std::vector<double> alpha = {0.5, 1.0, 2.0, 4.0, 0.2};
  const int k = int(alpha.size());
  const double a0 = 7.7;
  const int n = 40000;
  Eigen::MatrixXf z(k, n);
  for (int j = 0; j < k; ++j) z.row(j).setConstant(float(InverseConcentration(alpha[j])));
  Rng rng(24);
  Eigen::MatrixXf x;
  Dirichlet<float>::Sample(z, rng, &x);
  const Eigen::VectorXd m = x.cast<double>().rowwise().mean();
  for (int j = 0; j < k; ++j) {
    const double mu = alpha[j] / a0;
    // Var x_j = alpha_j (a0 - alpha_j) / (a0^2 (a0 + 1))
    const double se = std::sqrt(alpha[j] * (a0 - alpha[j]) / (a0 * a0 * (a0 + 1)) / n);
    EXPECT_NEAR(m(j), mu, 5 * se + 1e-6) << j;
  }
}

TEST(DirichletTest, TinyConcentrationsStayStrictlyInsideTheSimplex) {
  const int k = 5;
  const int n = 20000;
  Eigen::MatrixXf z = Eigen::MatrixXf::Constant(k, n, -30.0f);  // alpha ~ 1e-3
  Rng rng(25);
  Eigen::MatrixXf x;
  Dirichlet<float>::Sample(z, rng, &x);
  EXPECT_GT(x.minCoeff(), 0.0f);
  EXPECT_LT(x.maxCoeff(), 1.0f);
  EXPECT_GE(x.minCoeff(), 0.99e-6f);
  for (int i = 0; i < n; ++i) ASSERT_NEAR(x.col(i).sum(), 1.0f, 1e-5f) << i;
  Eigen::RowVectorXf logp;
  Dirichlet<float>::LogProb(z, x, &logp);
  EXPECT_TRUE(logp.allFinite());
  // Each sample sits near a vertex, each vertex equally likely, so the mean is still 1/K.
  const Eigen::VectorXd m = x.cast<double>().rowwise().mean();
  for (int j = 0; j < k; ++j) EXPECT_NEAR(m(j), 0.2, 5 * std::sqrt(0.16 / n)) << j;
  // And nearly all samples are nearly one-hot, as a Dirichlet with alpha << 1 should be: two
  // components share the mass beyond 1% with probability about C(K, 2) alpha log(100) ~ 5%.
  const double one_hot = (x.colwise().maxCoeff().array() > 0.99f).cast<double>().mean();
  EXPECT_GT(one_hot, 0.9);
  EXPECT_LT(one_hot, 0.999);
}

TEST(DirichletTest, SamplingIsReproducibleFromTheSeed) {
  Eigen::MatrixXd z = Eigen::MatrixXd::Constant(3, 4, 0.2);
  Rng a(26), b(26);
  Eigen::MatrixXd xa, xb;
  Dirichlet<double>::Sample(z, a, &xa);
  Dirichlet<double>::Sample(z, b, &xb);
  EXPECT_EQ(xa, xb);
}

class DirichletGradientTest : public ::testing::TestWithParam<double> {};

TEST_P(DirichletGradientTest, LogProbAndEntropyGradientsMatchFiniteDifferences) {
  const int k = 5;
  const int b = 4;
  Rng rng(27);
  // z around the parameter: alpha from ~1e-3 (z = -8) up to tens.
  Eigen::MatrixXd z = RandomMatrix(k, b, rng, 1.5).array() + GetParam();
  Eigen::MatrixXd x;
  Dirichlet<double>::Sample(RandomMatrix(k, b, rng), rng, &x);
  const Eigen::RowVectorXd wl = RandomMatrix(1, b, rng);
  const Eigen::RowVectorXd we = RandomMatrix(1, b, rng);

  auto logp_loss = [&] {
    Eigen::RowVectorXd logp;
    Dirichlet<double>::LogProb(z, x, &logp);
    return (wl.array() * logp.array()).sum();
  };
  auto entropy_loss = [&] {
    Eigen::RowVectorXd h;
    Dirichlet<double>::Entropy(z, &h);
    return (we.array() * h.array()).sum();
  };
  Eigen::MatrixXd dz_logp, dz_entropy, dz_both;
  Dirichlet<double>::LogProbGrad(z, x, wl, &dz_logp);
  Dirichlet<double>::EntropyGrad(z, we, &dz_entropy);
  Dirichlet<double>::LogProbEntropyGrad(z, x, wl, we, &dz_both);

  const auto n_logp = NumericGradient(z.data(), std::size_t(z.size()), logp_loss);
  const auto n_entropy = NumericGradient(z.data(), std::size_t(z.size()), entropy_loss);
  EXPECT_LT(MaxRelativeError(dz_logp.data(), n_logp), kMaxRelativeError);
  EXPECT_LT(MaxRelativeError(dz_entropy.data(), n_entropy), kMaxRelativeError);
  EXPECT_LT((dz_both - dz_logp - dz_entropy).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_GT(dz_logp.norm(), 1e-3);
  EXPECT_GT(dz_entropy.norm(), 1e-3);
}

// The terms LogProbEntropy keeps give LogProbEntropyGrad the values it would compute itself, to
// the bit, and log p and H do not change for keeping them; a second, smaller batch reuses them.
TEST_P(DirichletGradientTest, KeptTermsChangeNoBit) {
  const int k = 5;
  Rng rng(29);
  for (int b : {6, 3}) {
    const Eigen::MatrixXf z =
        (RandomMatrix(k, b, rng, 1.5).array() + GetParam()).matrix().cast<float>();
    Eigen::MatrixXf x;
    Dirichlet<float>::Sample(z, rng, &x);
    const Eigen::RowVectorXf wl = RandomMatrix(1, b, rng).cast<float>();
    const Eigen::RowVectorXf we = RandomMatrix(1, b, rng).cast<float>();
    Eigen::RowVectorXf logp, h, logp_kept, h_kept;
    Eigen::MatrixXf dz, dz_kept;
    DirichletTerms terms;
    Dirichlet<float>::LogProbEntropy(z, x, &logp, &h);
    Dirichlet<float>::LogProbEntropy(z, x, &logp_kept, &h_kept, &terms);
    Dirichlet<float>::LogProbEntropyGrad(z, x, wl, we, &dz);
    Dirichlet<float>::LogProbEntropyGrad(z, x, wl, we, &dz_kept, &terms);
    EXPECT_TRUE((logp.array() == logp_kept.array()).all()) << "batch " << b;
    EXPECT_TRUE((h.array() == h_kept.array()).all()) << "batch " << b;
    EXPECT_TRUE((dz.array() == dz_kept.array()).all()) << "batch " << b;
    EXPECT_GT(dz.norm(), 1e-3);
  }
}

INSTANTIATE_TEST_SUITE_P(ConcentrationRanges, DirichletGradientTest,
                         ::testing::Values(-4.0, 0.0, 2.5));

}  // namespace
}  // namespace uavmec::nn
