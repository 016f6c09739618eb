// Statistics across training seeds for the comparison of methods (deploy/reproduce.sh): Welch's
// unequal-variance t-test with the t-interval of the difference of means, Jain's fairness
// index, and the trailing mean that smooths learning curves. Intervals of one sample are
// eval::Summarize's (report.h).
#pragma once

#include <vector>

namespace uavmec::eval {

// Two-sided quantile t_{p, df} of Student's t (df may be fractional, as Welch's is).
double StudentTQuantile(double p, double df);

struct WelchResult {
  // False when neither sample has two values: there is no variance to test against.
  bool valid = false;
  double mean_a = 0, mean_b = 0;
  double diff = 0;                 // mean_a - mean_b
  double t = 0, df = 0, p = 1;     // two-sided p-value
  double ci_low = 0, ci_high = 0;  // the `level` interval of diff
};

// Welch's t-test of mean(a) against mean(b). A sample of one value is a constant reference (a
// deterministic baseline evaluated once): its variance is 0 and the test becomes the one-sample t
// of the other side, df = n - 1. Both variances 0: p is 0 if the means differ, else 1.
WelchResult WelchTest(const std::vector<double>& a, const std::vector<double>& b,
                      double level = 0.95);

// Seeds per method, as many on both sides, at which a difference `diff` between two methods
// whose seeds spread with standard deviations sd_a and sd_b would be decided by Welch's two-sided
// test at 95%: the smallest n >= 2 with |diff| / se(n) >= t_{0.975, df(n)} + t_{power, df(n)},
// se(n) = sqrt((sd_a^2 + sd_b^2) / n) and df(n) Welch's. power 0.5 (t_{0.5} = 0): a sample
// whose mean difference and spread are exactly these reaches p < 0.05; 0.8: the usual 80% power.
// -1 when diff is 0, both spreads are 0, or no n up to max_n is enough.
int SeedsToDecide(double diff, double sd_a, double sd_b, double power, int max_n = 1000000);

// Jain's index (sum x)^2 / (n sum x^2): 1 when every entry is equal, 1/n when one takes all.
// NaN when every entry is 0 (nothing was shared).
double JainIndex(const std::vector<double>& x);

// out[i] = the mean of v[max(0, i - window + 1) .. i]: each point the mean of the last `window`
// rows up to it (fewer at the start), so a curve never sees rows after its own.
std::vector<double> TrailingMean(const std::vector<double>& v, int window);

}  // namespace uavmec::eval
