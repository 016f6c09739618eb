#include "nn/gemm_rate.h"

#include <Eigen/Core>
#include <algorithm>

#include "base/clock.h"

namespace uavmec::nn {

double MeasureGemmGflops(double seconds) {
  const Eigen::MatrixXf w = Eigen::MatrixXf::Random(kGemmRateRows, kGemmRateRows);
  const Eigen::MatrixXf x = Eigen::MatrixXf::Random(kGemmRateRows, kGemmRateColumns);
  Eigen::MatrixXf y(kGemmRateRows, kGemmRateColumns);
  const double flop = 2.0 * kGemmRateRows * kGemmRateRows * kGemmRateColumns;
  // ~1 MFLOP a product: 0.45 ms a window at 140 GFLOP/s, 1.3 ms at 50, short enough to fall
  // between the scheduler's preemptions on a shared core (windows of 1,024 products measured
  // 66 GFLOP/s beside five busy sessions where windows of 64 measured 145, the idle rate).
  constexpr int kPerWindow = 64;
  const std::int64_t end = MonotonicNs() + NsFromSeconds(seconds);
  double best = 0;
  do {
    const std::int64_t start = MonotonicNs();
    for (int i = 0; i < kPerWindow; ++i) {
      y.noalias() = w * x;
      // Keeps the compiler from dropping products whose result is never read.
      asm volatile("" : : "r"(y.data()) : "memory");
    }
    const double s = SecondsSince(start);
    if (s > 0) best = std::max(best, flop * kPerWindow / s * 1e-9);
  } while (MonotonicNs() < end);
  return best;
}

}  // namespace uavmec::nn
