// The arithmetic rate the learner's floor is measured against: Eigen's float GEMM of a 64x64
// weight by a 64x120 minibatch (the paper's hidden width and E x T / 4 columns), on the calling
// thread. uavmec_bench_learner and every training run (learner_summary.json's "floor") divide
// their FLOP by it, so their floor fractions are the same ratio.
#pragma once

namespace uavmec::nn {

inline constexpr int kGemmRateRows = 64, kGemmRateColumns = 120;

// GFLOP/s (2 x 64 x 64 x 120 per product) of the fastest window of 64 products among those that
// fit in `seconds`: the machine's rate, not what a neighbour on a shared core left of it during
// the measurement (the run's own losses to sharing then show in its fraction).
double MeasureGemmGflops(double seconds);

}  // namespace uavmec::nn
