#include "nn/special_functions.h"

#include <algorithm>

namespace uavmec::nn::special {
namespace {

using Lane = Eigen::Array<double, kLane, 1>;

constexpr double kHalfLog2Pi = 0.91893853320467274178;  // log(2 pi) / 2
constexpr double kShift = 8.0;  // recurrence steps before the asymptotic series

// Applies `f` (Lane -> Lane) to n arguments, lane by lane; the tail is padded with ones so that
// every argument goes through the same vector code.
template <typename F>
void Map1(const double* x, Eigen::Index n, double* out, F f) {
  Eigen::Index i = 0;
  for (; i + kLane <= n; i += kLane) {
    const Lane in = Eigen::Map<const Lane>(x + i);
    Eigen::Map<Lane>(out + i) = f(in);
  }
  if (i < n) {
    Lane in = Lane::Ones();
    std::copy(x + i, x + n, in.data());
    const Lane r = f(in);
    std::copy(r.data(), r.data() + (n - i), out + i);
  }
}

// sum_{i < 8} 1 / (x + i) and sum_{i < 8} 1 / (x + i)^2: the recurrences' correction terms.
Lane ShiftSum(const Lane& x) {
  Lane s = x.inverse();
  for (int i = 1; i < kShift; ++i) s += (x + double(i)).inverse();
  return s;
}
Lane ShiftSumSquares(const Lane& x) {
  Lane s = x.inverse().square();
  for (int i = 1; i < kShift; ++i) s += (x + double(i)).inverse().square();
  return s;
}

Lane LogGammaLane(const Lane& x) {
  const Lane y = x + kShift, r = y.inverse(), r2 = r.square();
  // lgamma(y) = (y - 1/2) log y - y + log(2 pi) / 2 + sum_n B_2n / (2n (2n - 1) y^(2n - 1))
  const Lane series =
      r *
      (1.0 / 12 -
       r2 * (1.0 / 360 -
             r2 * (1.0 / 1260 - r2 * (1.0 / 1680 - r2 * (1.0 / 1188 - r2 * (691.0 / 360360 -
                                                                            r2 * (1.0 / 156)))))));
  const Lane stirling = (y - 0.5) * y.log() - y + kHalfLog2Pi + series;
  // lgamma(x) = lgamma(x + 8) - log(x (x + 1) ... (x + 7)), the product in two halves so that it
  // stays finite for any float concentration.
  const Lane low = x * (x + 1.0) * (x + 2.0) * (x + 3.0);
  const Lane high = (x + 4.0) * (x + 5.0) * (x + 6.0) * (x + 7.0);
  return stirling - low.log() - high.log();
}

Lane DigammaLane(const Lane& x) {
  const Lane y = x + kShift, r = y.inverse(), r2 = r.square();
  // psi(y) = log y - 1 / (2y) - sum_n B_2n / (2n y^2n)
  const Lane series =
      r2 *
      (1.0 / 12 -
       r2 * (1.0 / 120 -
             r2 * (1.0 / 252 -
                   r2 * (1.0 / 240 - r2 * (1.0 / 132 - r2 * (691.0 / 32760 - r2 * (1.0 / 12)))))));
  return y.log() - 0.5 * r - series - ShiftSum(x);
}

Lane TrigammaLane(const Lane& x) {
  const Lane y = x + kShift, r = y.inverse(), r2 = r.square();
  // psi'(y) = 1 / y + 1 / (2 y^2) + sum_n B_2n / y^(2n + 1)
  const Lane series =
      r * r2 *
      (1.0 / 6 -
       r2 * (1.0 / 30 -
             r2 * (1.0 / 42 -
                   r2 * (1.0 / 30 -
                         r2 * (5.0 / 66 -
                               r2 * (691.0 / 2730 - r2 * (7.0 / 6 - r2 * (3617.0 / 510))))))));
  return r + 0.5 * r2 + series + ShiftSumSquares(x);
}

}  // namespace

void LogGamma(const double* x, Eigen::Index n, double* out) { Map1(x, n, out, LogGammaLane); }
void Digamma(const double* x, Eigen::Index n, double* out) { Map1(x, n, out, DigammaLane); }
void Trigamma(const double* x, Eigen::Index n, double* out) { Map1(x, n, out, TrigammaLane); }
void Log(const double* x, Eigen::Index n, double* out) {
  Map1(x, n, out, [](const Lane& v) -> Lane { return v.log(); });
}

void SoftplusSigmoid(const double* z, Eigen::Index n, double offset, double* alpha,
                     double* dalpha) {
  for (Eigen::Index i = 0; i < n; i += kLane) {
    const Eigen::Index m = std::min(kLane, n - i);
    Lane v = Lane::Zero();
    std::copy(z + i, z + i + m, v.data());
    // Each term is evaluated into a lane of its own: Eigen vectorises log, exp and division but
    // not select(), which would evaluate its operands one coefficient at a time.
    const Lane e = (-v.abs()).exp();
    const Lane u = 1.0 + e, d = u - 1.0;
    const Lane log_u = u.log(), ratio = e / d;
    // log1p(e) = log(u) e / (u - 1) with u = 1 + e, exact to rounding where u - 1 loses e's bits
    // (Goldberg's form: the vector units have log, not log1p); e itself where u rounds to 1.
    const Lane log1p_e = (d == 0.0).select(e, log_u * ratio);
    const Lane a = v.max(0.0) + log1p_e + offset;
    std::copy(a.data(), a.data() + m, alpha + i);
    if (dalpha != nullptr) {
      // sigmoid(z) = 1 / (1 + e^-z): 1 / u for z >= 0, e / u below.
      const Lane inv_u = u.inverse(), e_over_u = e * inv_u;
      const Lane s = (v >= 0.0).select(inv_u, e_over_u);
      std::copy(s.data(), s.data() + m, dalpha + i);
    }
  }
}

}  // namespace uavmec::nn::special
