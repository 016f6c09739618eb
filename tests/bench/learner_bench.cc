// Learner throughput against the arithmetic floor (issue: learning core, item 8). The floor is
// the FLOP count of the work (rl/flop_model.h, the model every training run reports with) divided
// by the 64x64 * 64x120 float GEMM rate (nn/gemm_rate.h) measured at the start of this same run;
// Google Benchmark's rates are per CPU second, so `floor_fraction` is a ratio that a noisy
// machine does not move much.
//   BM_ActorAct/B      both policies forward + sampling, per agent step, at batch B
//   BM_Update/algo     one update round of one world, every UAV's agent on its B = E x T = 480
//                      samples (10 epochs, 4 minibatches), on one thread: ppo, dppoil, mappo
//   BM_OffPolicyUpdate/algo  one round of DDPG / MADDPG on a full-enough replay: 48 gradient steps
//                      per agent on each method's default minibatch (256), on one thread
//                      (gradient steps/s, samples/s)
//   BM_ReplaySample    drawing and gathering one minibatch of 256 transitions
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdio>
#include <ctime>

#include "config/config.h"
#include "nn/gemm_rate.h"
#include "rl/algorithm.h"
#include "rl/flop_model.h"
#include "rl/learner_core.h"
#include "rl/replay.h"
#include "rl/rollout.h"
#include "sim/world.h"

namespace uavmec {
namespace {

double g_gemm_gflops = 0;  // measured once in main()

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
  ReportFlops(state,
              rl::ForwardFlop(actor.flight().sizes()) + rl::ForwardFlop(actor.alloc().sizes()),
              static_cast<double>(state.iterations()) * batch);
}
BENCHMARK(BM_ActorAct)->Arg(64)->Arg(256)->Unit(benchmark::kMicrosecond);

// One world's batch of E = 16 episodes from the initial policies, every UAV, and the expert pairs.
struct UpdateFixture {
  config::RunConfig cfg = config::DefaultConfig();
  sim::SimParams p = config::ToSimParams(cfg);
  std::vector<rl::Trajectory> batch;
  std::vector<rl::ExpertSamples> expert;

  UpdateFixture() {
    // Every epoch runs, so the FLOP count below is the work done (the same batch again and again
    // would trip target-KL early stopping).
    cfg.mutable_ppo()->set_target_kl(0);
    rl::LearnerCore core(cfg, 1);
    const sim::Layout layout = sim::Layout::Generate(p);
    sim::World world(p, layout, 16);
    world.Reset(1, 0);
    std::vector<rl::Actor> actors;
    std::vector<rl::TrajectoryRecorder> rec;
    std::vector<Rng> rng;
    for (int u = 0; u < p.num_uavs; ++u) {
      actors.emplace_back(p.ObsDim(), p.AllocDim(), 64, 2);
      actors.back().ImportWeights(core.Weights(u));
      rec.emplace_back(u, 16, p.slots, p.ObsDim(), p.AllocDim());
      rec.back().Begin(0, 0, 0, 0);
      rng.emplace_back(2 + u);
    }
    rl::PlayRecorded(world, actors, rng.data(), rec.data());
    for (int u = 0; u < p.num_uavs; ++u) batch.push_back(rec[u].trajectory());
    expert = rl::CollectExpertSamples(p, layout, 16, 3, 0, 64);
  }
};

void BM_Update(benchmark::State& state) {
  const auto kind = static_cast<config::Run::Algorithm>(state.range(0));
  static UpdateFixture f;
  const config::RunConfig cfg = rl::WithAlgorithm(f.cfg, rl::AlgorithmName(kind));
  const rl::AgentLayout layout = rl::AgentLayout::FromConfig(cfg);
  auto algorithm = rl::MakeAlgorithm(cfg, layout);
  for (const auto& s : f.expert) algorithm->AddExpertSamples(s.uav, s);
  rl::Round round;
  round.progress = {0, cfg.run().episodes()};
  for (int u = 0; u < f.p.num_uavs; ++u) round.batches.push_back({u, {&f.batch[u]}});
  const rl::ParallelFor serial = [](int count, const std::function<void(int)>& task) {
    for (int i = 0; i < count; ++i) task(i);
  };
  const int n = f.batch[0].agent_steps() * f.p.num_uavs;
  std::vector<rl::UpdateStats> stats;
  for (auto _ : state) {
    stats = algorithm->Update(round, serial);
    benchmark::DoNotOptimize(stats);
  }
  // The library's FLOP model (rl/flop_model.h), the one every training run reports: with
  // target-KL off every iteration runs every epoch, so the last round's count is each round's.
  const double per_sample = rl::RoundFlop(cfg, layout, stats) / n;
  state.SetLabel(rl::AlgorithmName(kind));
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["MFLOP_per_sample"] = per_sample * 1e-6;
  ReportFlops(state, per_sample, static_cast<double>(state.iterations()) * n);
}
BENCHMARK(BM_Update)
    ->ArgName("algorithm")
    ->Arg(config::Run::PPO)
    ->Arg(config::Run::DPPOIL)
    ->Arg(config::Run::MAPPO)
    ->Unit(benchmark::kMillisecond);

void BM_OffPolicyUpdate(benchmark::State& state) {
  const auto kind = static_cast<config::Run::Algorithm>(state.range(0));
  static UpdateFixture f;
  config::RunConfig cfg = rl::WithAlgorithm(f.cfg, rl::AlgorithmName(kind));
  // The replay must hold a warm-up's worth before the first gradient step.
  cfg.mutable_exploration()->set_warmup_transitions(0);
  const rl::AgentLayout layout = rl::AgentLayout::FromConfig(cfg);
  auto algorithm = rl::MakeAlgorithm(cfg, layout);
  rl::Round round;
  round.progress = {0, cfg.run().episodes()};
  for (int u = 0; u < f.p.num_uavs; ++u) round.batches.push_back({u, {&f.batch[u]}});
  const rl::ParallelFor serial = [](int count, const std::function<void(int)>& task) {
    for (int i = 0; i < count; ++i) task(i);
  };
  algorithm->Update(round, serial);  // fills the replay
  std::vector<rl::UpdateStats> stats;
  for (auto _ : state) {
    stats = algorithm->Update(round, serial);
    benchmark::DoNotOptimize(stats);
  }
  // Every round takes the same gradient steps on a full-enough replay (rl/flop_model.h).
  const int n = f.p.num_uavs;
  const double steps = stats[0].Get("gradient_steps");
  const double samples =
      static_cast<double>(state.iterations()) * steps * n *
      (kind == config::Run::MADDPG ? cfg.ddpg().maddpg_minibatch() : cfg.ddpg().minibatch());
  const double per_sample =
      rl::RoundFlop(cfg, layout, stats) / (samples / static_cast<double>(state.iterations()));
  state.SetLabel(rl::AlgorithmName(kind));
  state.counters["gradient_steps_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * steps * n, benchmark::Counter::kIsRate);
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.counters["MFLOP_per_sample"] = per_sample * 1e-6;
  ReportFlops(state, per_sample, samples);
}
BENCHMARK(BM_OffPolicyUpdate)
    ->ArgName("algorithm")
    ->Arg(config::Run::DDPG)
    ->Arg(config::Run::MADDPG)
    ->Unit(benchmark::kMillisecond);

void BM_ReplaySample(benchmark::State& state) {
  const sim::SimParams p = config::ToSimParams(config::DefaultConfig());
  const int od = p.ObsDim(), ad = 2 + p.AllocDim();
  rl::ReplayBuffer replay(od, ad, 1, 100000);
  std::vector<float> obs(od, 0.5f), action(ad, 0.1f);
  const float reward = 1;
  for (int i = 0; i < 100000; ++i) replay.Append(obs.data(), action.data(), &reward, i % 30 == 29);
  Rng rng(4);
  std::vector<std::int64_t> idx;
  Eigen::MatrixXf batch(od, 256);
  for (auto _ : state) {
    replay.Sample(rng, 256, &idx);
    for (int i = 0; i < 256; ++i) {
      batch.col(i) = Eigen::Map<const Eigen::VectorXf>(replay.obs(idx[i]), od);
    }
    benchmark::DoNotOptimize(batch.data());
  }
  state.SetItemsProcessed(state.iterations() * 256);
}
BENCHMARK(BM_ReplaySample)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace uavmec

int main(int argc, char** argv) {
  uavmec::g_gemm_gflops = uavmec::nn::MeasureGemmGflops(0.5);
  std::printf("GEMM floor (64x64 * 64x120, float, one core): %.1f GFLOP/s\n",
              uavmec::g_gemm_gflops);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
