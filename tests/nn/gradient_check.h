// Central finite differences for the gradient checks, in double precision.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace uavmec::nn::testing {

inline constexpr double kFdStep = 1e-6;
inline constexpr double kMaxRelativeError = 1e-4;

// d f / d v_i by (f(v + h e_i) - f(v - h e_i)) / 2h for every element of v, restoring v after.
template <typename Scalar>
std::vector<double> NumericGradient(Scalar* v, std::size_t n, const std::function<double()>& f,
                                    double h = kFdStep) {
  std::vector<double> grad(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Scalar saved = v[i];
    v[i] = saved + h;
    const double up = f();
    v[i] = saved - h;
    const double down = f();
    v[i] = saved;
    grad[i] = (up - down) / (2.0 * h);
  }
  return grad;
}

// max_i |a_i - n_i| / max(|a_i| + |n_i|, floor): relative where the gradient is not tiny, absolute
// below `floor`, so entries that are zero in both do not divide by zero.
template <typename A>
double MaxRelativeError(const A& analytic, const std::vector<double>& numeric,
                        double floor = 1e-6) {
  double worst = 0.0;
  for (std::size_t i = 0; i < numeric.size(); ++i) {
    const double a = static_cast<double>(analytic[i]);
    const double n = numeric[i];
    worst = std::max(worst, std::abs(a - n) / std::max(std::abs(a) + std::abs(n), floor));
  }
  return worst;
}

}  // namespace uavmec::nn::testing
