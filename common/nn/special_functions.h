// The Dirichlet's special functions, evaluated over many arguments at once in double precision.
//
// A PPO minibatch needs lgamma, digamma and trigamma of every concentration and a softplus and a
// log of every component: per sample more than the policy network's own arithmetic when each is a
// scalar library call. These evaluate eight arguments per step with Eigen's vectorised log and
// exp (docs/model.md, "Dirichlet numerics"):
//   - lgamma, digamma and trigamma shift the argument by eight with the recurrences
//     Gamma(x + 1) = x Gamma(x), psi(x + 1) = psi(x) + 1 / x, psi'(x + 1) = psi'(x) - 1 / x^2,
//     then take the asymptotic (Stirling) series at y = x + 8 >= 8, where its first omitted term is
//     below 1e-15 relative;
//   - softplus(z) = max(z, 0) + log1p(e^-|z|) and sigmoid(z) share one exp.
// Against Boost.Math they agree to 2e-14 relative (absolute where the value is below 1) for
// x in [1e-3, 1e8], the range a concentration softplus(z) + 1e-3 takes
// (tests/nn/special_functions_test.cc).
//
// Every argument is evaluated in a full lane of eight, the tail of a batch padded, so a value's
// result does not depend on where it sits in a batch: a term computed once and kept is the very
// double a later recomputation gives.
#pragma once

#include <Eigen/Core>

namespace uavmec::nn::special {

inline constexpr Eigen::Index kLane = 8;

// out[i] = f(x[i]) for i < n; x[i] > 0. `out` may alias `x`.
void LogGamma(const double* x, Eigen::Index n, double* out);
void Digamma(const double* x, Eigen::Index n, double* out);
void Trigamma(const double* x, Eigen::Index n, double* out);
void Log(const double* x, Eigen::Index n, double* out);

// alpha[i] = softplus(z[i]) + offset and, if dalpha is not null, dalpha[i] = sigmoid(z[i]), its
// derivative.
void SoftplusSigmoid(const double* z, Eigen::Index n, double offset, double* alpha, double* dalpha);

}  // namespace uavmec::nn::special
