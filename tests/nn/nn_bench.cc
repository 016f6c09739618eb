// Throughput of the nn library against the arithmetic floor (docs/throughput.md): the plain
// 64x64 * 64xB float GEMM is measured in the same binary, so the MLP figures can be quoted as a
// fraction of it (a ratio is stable on a noisy machine, seconds are not). State the build flags
// (UAVMEC_NATIVE on or off) with any figure.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include "base/rng.h"
#include "nn/distributions.h"
#include "nn/mlp.h"

namespace uavmec::nn {
namespace {

Eigen::MatrixXf RandomMatrix(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = static_cast<float>(rng.Normal());
  }
  return m;
}

// FLOP of one forward per sample: 2 * sum of in * out over the layers.
double ForwardFlopPerSample(const Mlp<float>& net) {
  double f = 0;
  for (const auto& s : net.layer_shapes()) f += 2.0 * s.in * s.out;
  return f;
}

void BM_Gemm64(benchmark::State& state) {
  const Eigen::Index b = state.range(0);
  const Eigen::MatrixXf w = RandomMatrix(64, 64, 1);
  const Eigen::MatrixXf x = RandomMatrix(64, b, 2);
  Eigen::MatrixXf y(64, b);
  for (auto _ : state) {
    y.noalias() = w * x;
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.counters["GFLOPS"] = benchmark::Counter(2.0 * 64 * 64 * b * 1e-9 * state.iterations(),
                                                benchmark::Counter::kIsRate);
}

void BM_MlpForward(benchmark::State& state) {
  const Eigen::Index b = state.range(0);
  Mlp<float> net({82, 64, 64, 2});
  Rng rng(3);
  net.InitOrthogonal(rng, kPolicyHeadGain);
  const Eigen::MatrixXf x = RandomMatrix(82, b, 4);
  for (auto _ : state) {
    auto y = net.Forward(x);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * b);
  state.counters["GFLOPS"] = benchmark::Counter(
      ForwardFlopPerSample(net) * b * 1e-9 * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_MlpForwardBackward(benchmark::State& state) {
  const Eigen::Index b = state.range(0);
  Mlp<float> net({82, 64, 64, 2});
  Rng rng(5);
  net.InitOrthogonal(rng, kPolicyHeadGain);
  const Eigen::MatrixXf x = RandomMatrix(82, b, 6);
  const Eigen::MatrixXf dy = RandomMatrix(2, b, 7);
  // Forward F, weight gradients F, and the delta propagation below every layer but the first.
  const double fwd = ForwardFlopPerSample(net);
  const double first = 2.0 * 82 * 64;
  const double flop = (3.0 * fwd - first) * b;
  for (auto _ : state) {
    net.Forward(x);
    net.Backward(x, dy);
    benchmark::DoNotOptimize(net.grads().data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * b);
  state.counters["GFLOPS"] =
      benchmark::Counter(flop * 1e-9 * state.iterations(), benchmark::Counter::kIsRate);
}

// The scalar special functions of the Dirichlet (K = S+1 = 5) for a PPO minibatch.
void BM_DirichletLogProbEntropyGrad(benchmark::State& state) {
  const Eigen::Index b = state.range(0);
  const Eigen::MatrixXf z = RandomMatrix(5, b, 8);
  Rng rng(9);
  Eigen::MatrixXf x, dz;
  Dirichlet<float>::Sample(z, rng, &x);
  const Eigen::RowVectorXf w = Eigen::RowVectorXf::Constant(b, 0.01f);
  Eigen::RowVectorXf logp, h;
  for (auto _ : state) {
    Dirichlet<float>::LogProbEntropy(z, x, &logp, &h);
    Dirichlet<float>::LogProbEntropyGrad(z, x, w, w, &dz);
    benchmark::DoNotOptimize(dz.data());
  }
  state.SetItemsProcessed(state.iterations() * b);
}

void BM_DirichletSample(benchmark::State& state) {
  const Eigen::Index b = state.range(0);
  const Eigen::MatrixXf z = RandomMatrix(5, b, 10);
  Rng rng(11);
  Eigen::MatrixXf x;
  for (auto _ : state) {
    Dirichlet<float>::Sample(z, rng, &x);
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(state.iterations() * b);
}

BENCHMARK(BM_Gemm64)->Arg(16)->Arg(64)->Arg(120)->Arg(256);
BENCHMARK(BM_MlpForward)->Arg(16)->Arg(64)->Arg(120)->Arg(256);
BENCHMARK(BM_MlpForwardBackward)->Arg(64)->Arg(120)->Arg(256);
BENCHMARK(BM_DirichletLogProbEntropyGrad)->Arg(120);
BENCHMARK(BM_DirichletSample)->Arg(16);

}  // namespace
}  // namespace uavmec::nn

BENCHMARK_MAIN();
