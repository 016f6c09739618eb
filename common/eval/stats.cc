#include "eval/stats.h"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>

namespace uavmec::eval {
namespace {

struct Moments {
  double n = 0, mean = 0, var = 0;  // var: sample variance (n - 1); 0 for a single value
};

Moments MomentsOf(const std::vector<double>& v) {
  Moments m;
  m.n = static_cast<double>(v.size());
  if (v.empty()) return m;
  for (double x : v) m.mean += x;
  m.mean /= m.n;
  if (v.size() < 2) return m;
  for (double x : v) m.var += (x - m.mean) * (x - m.mean);
  m.var /= m.n - 1;
  return m;
}

}  // namespace

double StudentTQuantile(double p, double df) {
  return boost::math::quantile(boost::math::students_t(df), p);
}

int SeedsToDecide(double diff, double sd_a, double sd_b, double power, int max_n) {
  const double va = sd_a * sd_a, vb = sd_b * sd_b;
  if (diff == 0 || !(va + vb > 0) || !std::isfinite(diff)) return -1;
  auto decided = [&](int n) {
    const double qa = va / n, qb = vb / n, se2 = qa + qb;
    const double df = se2 * se2 / ((qa * qa + qb * qb) / (n - 1));
    const double need =
        StudentTQuantile(0.975, df) + (power > 0.5 ? StudentTQuantile(power, df) : 0);
    return std::abs(diff) / std::sqrt(se2) >= need;
  };
  if (!decided(max_n)) return -1;
  // What is needed falls with n and |diff| / se grows with it: bisect for the first n decided.
  int lo = 1, hi = max_n;  // decided(hi), and n = lo is below the smallest allowed
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    (decided(mid) ? hi : lo) = mid;
  }
  return hi;
}

WelchResult WelchTest(const std::vector<double>& a, const std::vector<double>& b, double level) {
  WelchResult r;
  const Moments ma = MomentsOf(a), mb = MomentsOf(b);
  r.mean_a = ma.mean;
  r.mean_b = mb.mean;
  r.diff = ma.mean - mb.mean;
  r.ci_low = r.ci_high = r.diff;
  if (a.empty() || b.empty() || (a.size() < 2 && b.size() < 2)) return r;
  r.valid = true;
  const double qa = ma.var / ma.n, qb = mb.var / mb.n;
  const double se2 = qa + qb;
  if (!(se2 > 0)) {
    r.df = std::numeric_limits<double>::infinity();
    r.t = r.diff == 0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), r.diff);
    r.p = r.diff == 0 ? 1.0 : 0.0;
    return r;
  }
  // Welch-Satterthwaite; a constant side contributes nothing (and has no n - 1 to divide by).
  double denom = 0;
  if (qa > 0) denom += qa * qa / (ma.n - 1);
  if (qb > 0) denom += qb * qb / (mb.n - 1);
  r.df = se2 * se2 / denom;
  const double se = std::sqrt(se2);
  r.t = r.diff / se;
  const boost::math::students_t dist(r.df);
  r.p = 2 * boost::math::cdf(boost::math::complement(dist, std::abs(r.t)));
  const double half = boost::math::quantile(dist, 0.5 + level / 2) * se;
  r.ci_low = r.diff - half;
  r.ci_high = r.diff + half;
  return r;
}

double JainIndex(const std::vector<double>& x) {
  double sum = 0, sum2 = 0;
  for (double v : x) sum += v, sum2 += v * v;
  if (x.empty() || !(sum2 > 0)) return std::numeric_limits<double>::quiet_NaN();
  return sum * sum / (static_cast<double>(x.size()) * sum2);
}

std::vector<double> TrailingMean(const std::vector<double>& v, int window) {
  std::vector<double> out(v.size());
  const std::size_t w = static_cast<std::size_t>(std::max(window, 1));
  double sum = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= w) sum -= v[i - w];
    out[i] = sum / static_cast<double>(std::min(i + 1, w));
  }
  return out;
}

}  // namespace uavmec::eval
