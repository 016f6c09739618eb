// The Dirichlet's batch special functions against Boost.Math (which promotes double to long
// double by default, so it is the more accurate side) and against known values.
#include "nn/special_functions.h"

#include <gtest/gtest.h>

#include <boost/math/special_functions/digamma.hpp>
#include <boost/math/special_functions/gamma.hpp>
#include <boost/math/special_functions/trigamma.hpp>
#include <cmath>
#include <vector>

namespace uavmec::nn::special {
namespace {

// The stated accuracy (nn/special_functions.h): relative, or absolute where |f| < 1.
constexpr double kTolerance = 2e-14;

// Log-spaced over [1e-3, 1e8], the concentrations softplus(z) + 1e-3 a policy can produce, with
// the integers and half-integers near the series' switch-over and the roots of lgamma and psi.
std::vector<double> Arguments() {
  std::vector<double> x;
  for (int i = 0; i <= 4000; ++i) x.push_back(1e-3 * std::pow(1e11, i / 4000.0));
  for (int i = 1; i <= 40; ++i) x.push_back(0.5 * i);
  x.push_back(1.4616321449683623);  // psi's positive root
  return x;
}

template <typename Batch, typename Reference>
double WorstError(Batch batch, Reference reference, double* worst_x) {
  const std::vector<double> x = Arguments();
  std::vector<double> out(x.size());
  batch(x.data(), static_cast<Eigen::Index>(x.size()), out.data());
  double worst = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double ref = reference(x[i]);
    const double err = std::abs(out[i] - ref) / std::max(1.0, std::abs(ref));
    if (err > worst) {
      worst = err;
      *worst_x = x[i];
    }
  }
  return worst;
}

TEST(SpecialFunctions, LogGammaAgreesWithBoostOverTheConcentrationRange) {
  double at = 0;
  const double err = WorstError(
      LogGamma, [](double x) { return boost::math::lgamma(x); }, &at);
  EXPECT_LT(err, kTolerance) << "worst at x = " << at;
}

TEST(SpecialFunctions, DigammaAgreesWithBoostOverTheConcentrationRange) {
  double at = 0;
  const double err = WorstError(
      Digamma, [](double x) { return boost::math::digamma(x); }, &at);
  EXPECT_LT(err, kTolerance) << "worst at x = " << at;
}

TEST(SpecialFunctions, TrigammaAgreesWithBoostOverTheConcentrationRange) {
  double at = 0;
  const double err = WorstError(
      Trigamma, [](double x) { return boost::math::trigamma(x); }, &at);
  EXPECT_LT(err, kTolerance) << "worst at x = " << at;
}

TEST(SpecialFunctions, KnownValuesAtOneAndOneHalf) {
  const double x[2] = {1.0, 0.5};
  double lg[2], psi[2], psi1[2];
  LogGamma(x, 2, lg);
  Digamma(x, 2, psi);
  Trigamma(x, 2, psi1);
  constexpr double kEulerGamma = 0.57721566490153286061, kPi = 3.14159265358979323846;
  EXPECT_NEAR(lg[0], 0.0, 1e-14);                  // Gamma(1) = 1
  EXPECT_NEAR(lg[1], 0.5 * std::log(kPi), 1e-14);  // Gamma(1/2) = sqrt(pi)
  EXPECT_NEAR(psi[0], -kEulerGamma, 1e-14);        // psi(1) = -gamma
  EXPECT_NEAR(psi[1], -kEulerGamma - 2 * std::log(2.0), 1e-14);
  EXPECT_NEAR(psi1[0], kPi * kPi / 6, 1e-14);  // psi'(1) = zeta(2)
  EXPECT_NEAR(psi1[1], kPi * kPi / 2, 1e-14);  // psi'(1/2) = pi^2 / 2
}

// A kept Dirichlet term must be the double a recomputation gives, wherever the argument sits in
// its batch (in a full lane or in the padded tail).
TEST(SpecialFunctions, AValueDoesNotDependOnItsPlaceInTheBatch) {
  const double probe = 0.7312345;
  double lg_alone, psi_alone, psi1_alone, log_alone, a_alone, s_alone;
  LogGamma(&probe, 1, &lg_alone);
  Digamma(&probe, 1, &psi_alone);
  Trigamma(&probe, 1, &psi1_alone);
  Log(&probe, 1, &log_alone);
  SoftplusSigmoid(&probe, 1, 1e-3, &a_alone, &s_alone);
  for (int n : {3, 8, 13, 24}) {
    for (int at = 0; at < n; ++at) {
      std::vector<double> x(n, 2.5), lg(n), psi(n), psi1(n), lx(n), a(n), s(n);
      x[at] = probe;
      LogGamma(x.data(), n, lg.data());
      Digamma(x.data(), n, psi.data());
      Trigamma(x.data(), n, psi1.data());
      Log(x.data(), n, lx.data());
      SoftplusSigmoid(x.data(), n, 1e-3, a.data(), s.data());
      EXPECT_EQ(lg[at], lg_alone) << n << " " << at;
      EXPECT_EQ(psi[at], psi_alone) << n << " " << at;
      EXPECT_EQ(psi1[at], psi1_alone) << n << " " << at;
      EXPECT_EQ(lx[at], log_alone) << n << " " << at;
      EXPECT_EQ(a[at], a_alone) << n << " " << at;
      EXPECT_EQ(s[at], s_alone) << n << " " << at;
    }
  }
}

TEST(SpecialFunctions, SoftplusAndSigmoidByHandAndAgainstTheScalarForms) {
  std::vector<double> z = {0.0, 40.0, -40.0, 800.0, -800.0};
  for (int i = 0; i <= 600; ++i) z.push_back(-30.0 + 0.1 * i);
  std::vector<double> alpha(z.size()), dalpha(z.size());
  SoftplusSigmoid(z.data(), static_cast<Eigen::Index>(z.size()), 1e-3, alpha.data(), dalpha.data());
  EXPECT_NEAR(alpha[0], std::log(2.0) + 1e-3, 1e-16);  // softplus(0) = log 2
  EXPECT_EQ(dalpha[0], 0.5);
  EXPECT_NEAR(alpha[1], 40.0 + std::exp(-40.0) + 1e-3, 1e-13);
  EXPECT_NEAR(alpha[2], std::exp(-40.0) + 1e-3, 1e-19);  // e^-40 = 4.2e-18 is kept
  EXPECT_NEAR(dalpha[2], std::exp(-40.0), 1e-30);
  EXPECT_EQ(alpha[3], 800.0 + 1e-3);
  EXPECT_EQ(dalpha[3], 1.0);
  EXPECT_EQ(alpha[4], 1e-3);
  EXPECT_LT(dalpha[4], 1e-300);  // e^-800 underflows (to 0 or a subnormal)
  for (std::size_t i = 5; i < z.size(); ++i) {
    const double softplus = std::max(z[i], 0.0) + std::log1p(std::exp(-std::abs(z[i])));
    const double sigmoid = 1.0 / (1.0 + std::exp(-z[i]));
    EXPECT_NEAR(alpha[i], softplus + 1e-3, 1e-15 * std::max(1.0, alpha[i])) << z[i];
    EXPECT_NEAR(dalpha[i], sigmoid, 1e-15 * sigmoid) << z[i];
  }
  // dalpha may be null.
  double a = 0;
  SoftplusSigmoid(z.data(), 1, 1e-3, &a, nullptr);
  EXPECT_EQ(a, alpha[0]);
}

}  // namespace
}  // namespace uavmec::nn::special
