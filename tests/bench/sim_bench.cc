// Simulator throughput: UAV-slots per second of one sub-area batch (one rollout worker's work)
// with pre-drawn random actions, at E = 1, 16 and 64, with and without observation encoding.
// Goal (issue 2): >= 1,000,000 UAV-slots/s on one core.
#include <benchmark/benchmark.h>

#include <vector>

#include "base/rng.h"
#include "config/config.h"
#include "sim/sub_area.h"

namespace {

void BM_SubAreaSlot(benchmark::State& state) {
  const int replicas = static_cast<int>(state.range(0));
  const bool observe = state.range(1) != 0;
  const uavmec::sim::SimParams p = uavmec::config::ToSimParams(uavmec::config::DefaultConfig());
  const uavmec::sim::Layout layout = uavmec::sim::Layout::Generate(p);
  uavmec::sim::SubAreaBatch sub(p, layout, 0, replicas);
  std::vector<std::int64_t> ids(replicas);
  for (int r = 0; r < replicas; ++r) ids[r] = r;
  // Other UAVs parked at their sub-area centres.
  std::vector<double> positions(p.num_uavs * replicas * 2);
  for (int u = 0; u < p.num_uavs; ++u) {
    const auto c = uavmec::sim::SubAreaBounds(p, u).Centre();
    for (int r = 0; r < replicas; ++r) {
      positions[(u * replicas + r) * 2] = c[0];
      positions[(u * replicas + r) * 2 + 1] = c[1];
    }
  }
  // 64 slots' worth of random actions, cycled.
  constexpr int kActionSets = 64;
  uavmec::Rng rng(1);
  std::vector<float> a1(kActionSets * 2 * replicas), a2(kActionSets * p.AllocDim() * replicas);
  for (auto& v : a1) v = static_cast<float>(rng.Uniform(-1, 1));
  for (std::size_t i = 0; i < a2.size(); i += p.AllocDim()) {
    double total = 0;
    for (int j = 0; j < p.AllocDim(); ++j) total += (a2[i + j] = static_cast<float>(rng.Uniform()));
    for (int j = 0; j < p.AllocDim(); ++j) a2[i + j] = static_cast<float>(a2[i + j] / total);
  }
  std::vector<float> obs(p.ObsDim() * replicas), reward(replicas), terms(6 * replicas);
  sub.Reset(1, ids.data());
  int set = 0;
  for (auto _ : state) {
    if (sub.Done()) sub.Reset(1, ids.data());
    if (observe) sub.Observe(positions.data(), obs.data());
    sub.Step(&a1[set * 2 * replicas], &a2[set * p.AllocDim() * replicas]);
    sub.FinishSlot(positions.data(), reward.data(), terms.data());
    benchmark::DoNotOptimize(reward.data());
    set = (set + 1) % kActionSets;
  }
  state.counters["uav_slots_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * replicas, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SubAreaSlot)
    ->ArgNames({"E", "observe"})
    ->ArgsProduct({{1, 16, 64}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
