// Learner throughput against the arithmetic floor (issue: learning core, item 8). The floor is
// the FLOP count of the work divided by the 64x64 * 64xB float GEMM rate measured at the start of
// this same run, so `floor_fraction` is a ratio that a noisy machine does not move much.
//   BM_ActorAct/B      both policies forward + sampling, per agent step, at batch B
//   BM_Update/algo     one full agent update on B = E x T = 480 samples (10 epochs, 4 minibatches)
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdio>
#include <ctime>

#include "config/config.h"
#include "rl/agent.h"
#include "rl/learner_core.h"
#include "rl/rollout.h"
#include "sim/world.h"

namespace uavmec {
namespace {

double g_gemm_gflops = 0;  // measured once in main()

double MeasureGemmGflops() {
  Eigen::MatrixXf w = Eigen::MatrixXf::Random(64, 64), x = Eigen::MatrixXf::Random(64, 120),
                  y(64, 120);
  long reps = 0;
  const auto start = std::chrono::steady_clock::now();
  double elapsed = 0;
  while (elapsed < 0.5) {
    for (int i = 0; i < 1000; ++i) {
      y.noalias() = w * x;
      benchmark::DoNotOptimize(y.data());
    }
    reps += 1000;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return 2.0 * 64 * 64 * 120 * reps / elapsed * 1e-9;
}

double ForwardFlop(const std::vector<int>& sizes) {
  double f = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) f += 2.0 * sizes[l] * sizes[l + 1];
  return f;
}

// Forward, weight gradients (one more forward's worth) and the deltas below every layer but the
// first (no gradient is needed for the input).
double ForwardBackwardFlop(const std::vector<int>& sizes) {
  return 3.0 * ForwardFlop(sizes) - 2.0 * sizes[0] * sizes[1];
}

void ReportFlops(benchmark::State& state, double flop_per_item, double items) {
  const double total = flop_per_item * items;
  state.counters["GFLOPS"] = benchmark::Counter(total * 1e-9, benchmark::Counter::kIsRate);
  state.counters["gemm_GFLOPS"] = g_gemm_gflops;
  // Achieved rate over the GEMM rate: filled in by the counter machinery per run.
  state.counters["floor_fraction"] =
      benchmark::Counter(total * 1e-9 / g_gemm_gflops, benchmark::Counter::kIsRate);
}

void BM_ActorAct(benchmark::State& state) {
  const int batch = static_cast<int>(state.range(0));
  const sim::SimParams p = config::ToSimParams(config::DefaultConfig());
  rl::Actor actor(p.ObsDim(), p.AllocDim(), 64, 2);
  Rng rng(1);
  actor.Init(rng, -0.5);
  Eigen::MatrixXf obs = Eigen::MatrixXf::Random(p.ObsDim(), batch);
  Eigen::MatrixXf a1(2, batch), a2(p.AllocDim(), batch);
  Eigen::RowVectorXf l1(batch), l2(batch);
  for (auto _ : state) {
    actor.Act(obs.data(), batch, &rng, a1.data(), a2.data(), l1.data(), l2.data());
    benchmark::DoNotOptimize(a2.data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
  ReportFlops(state, ForwardFlop(actor.flight().sizes()) + ForwardFlop(actor.alloc().sizes()),
              static_cast<double>(state.iterations()) * batch);
}
BENCHMARK(BM_ActorAct)->Arg(64)->Arg(256)->Unit(benchmark::kMicrosecond);

// One UAV's batch of E = 16 episodes from the current policy, and a full expert buffer.
struct UpdateFixture {
  config::RunConfig cfg = config::DefaultConfig();
  sim::SimParams p = config::ToSimParams(cfg);
  std::vector<rl::Trajectory> batch;
  std::unique_ptr<rl::ExpertBuffer> expert;

  UpdateFixture() {
    // Every epoch runs, so the FLOP count below is the work done (the same batch again and again
    // would trip target-KL early stopping).
    cfg.mutable_ppo()->set_target_kl(0);
    rl::LearnerCore core(cfg, rl::Algo::kPpo, 1);
    const sim::Layout layout = sim::Layout::Generate(p);
    sim::World world(p, layout, 16);
    world.Reset(1, 0);
    rl::Actor actor(p.ObsDim(), p.AllocDim(), 64, 2);
    actor.ImportWeights(core.Weights(0));
    rl::TrajectoryRecorder rec(0, 16, p.slots, p.ObsDim(), p.AllocDim());
    rec.Begin(0, 0, 0, 0);
    Rng rng(2);
    std::vector<Rng> others;
    for (int u = 1; u < p.num_uavs; ++u) others.emplace_back(u);
    while (!world.Done()) {
      const int slot = world.sub(0).slot();
      world.Observe();
      for (int u = 0; u < p.num_uavs; ++u) {
        actor.Act(world.obs(u), 16, u == 0 ? &rng : &others[u - 1], world.a1(u), world.a2(u),
                  u == 0 ? rec.logp_flight(slot) : nullptr,
                  u == 0 ? rec.logp_alloc(slot) : nullptr);
      }
      rec.RecordActions(slot, world.obs(0), world.a1(0), world.a2(0));
      world.Step();
      rec.RecordOutcome(slot, world.reward(0), world.terms(0));
    }
    rec.Finish(world.sub(0));
    batch.push_back(rec.trajectory());
    expert = std::make_unique<rl::ExpertBuffer>(p.ObsDim(), p.AllocDim(), 64 * p.slots);
    for (const auto& s : rl::CollectExpertSamples(p, layout, 16, 3, 0, 64)) {
      if (s.uav == 0) expert->Add(s);
    }
  }
};

void BM_Update(benchmark::State& state) {
  const bool dppoil = state.range(0) != 0;
  static UpdateFixture f;
  rl::Agent agent(f.cfg, f.p.ObsDim(), f.p.AllocDim(), 16, dppoil, 7);
  const std::vector<const rl::Trajectory*> batch = {&f.batch[0]};
  const int n = f.batch[0].num_steps();
  for (auto _ : state) {
    auto stats = agent.Update(batch, dppoil ? f.expert.get() : nullptr, dppoil ? 1.0 : 0.0);
    benchmark::DoNotOptimize(stats);
  }
  // FLOP per sample: 10 epochs of forward + backward of flight, alloc and critic, the value
  // pre-pass, and for DPPOIL the discriminator: expert + agent pairs forward + backward, the
  // gradient penalty (input gradient and double backprop, ~5 forwards) and the reward pass.
  const auto& c = f.cfg.network();
  const auto flight = rl::LayerSizes(f.p.ObsDim(), c.hidden(), c.layers(), 2);
  const auto alloc = rl::LayerSizes(f.p.ObsDim(), c.hidden(), c.layers(), f.p.AllocDim());
  const auto critic = rl::LayerSizes(f.p.ObsDim(), c.hidden(), c.layers(), 1);
  const auto disc = rl::LayerSizes(f.p.ObsDim() + 2 + f.p.AllocDim(), c.hidden(), c.layers(), 1);
  const double per_sample =
      f.cfg.ppo().epochs() *
          (ForwardBackwardFlop(flight) + ForwardBackwardFlop(alloc) + ForwardBackwardFlop(critic)) +
      ForwardFlop(critic) +
      (dppoil ? 2.0 * ForwardBackwardFlop(disc) + 6.0 * ForwardFlop(disc) : 0.0);
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["MFLOP_per_sample"] = per_sample * 1e-6;
  ReportFlops(state, per_sample, static_cast<double>(state.iterations()) * n);
}
BENCHMARK(BM_Update)->ArgName("dppoil")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace uavmec

int main(int argc, char** argv) {
  uavmec::g_gemm_gflops = uavmec::MeasureGemmGflops();
  std::printf("GEMM floor (64x64 * 64x120, float, one core): %.1f GFLOP/s\n",
              uavmec::g_gemm_gflops);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
