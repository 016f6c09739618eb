// Integration tests: the real processes (uavmec_learner, uavmec_worker, uavmec_expert) talking
// real DDS on the loopback profile. Each test has its own run name and DDS domain, so tests can
// run in parallel.
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>

#include "config/config.h"
#include "fixture.h"
#include "process.h"
#include "rl/checkpoint_io.h"
#include "rl/checkpoint_state.h"
#include "rl/rollout.h"
#include "sim/world.h"
#include "transport/convert.h"
#include "transport/endpoint.h"
#include "transport/entity.h"
#include "transport/sequence.h"

namespace uavmec {
namespace {

using namespace std::chrono_literals;
using testing::Process;
using testing::WaitFor;

// (a) A short run: the version advances, every worker receives every version's weights (sync
// mode: a batch of version v is only accepted from a worker that holds v), and every
// fragment_seq arrives without a gap.
TEST_F(Integration, ShortRunAdvancesVersionsWithoutGaps) {
  const std::string cfg = Config("episodes: 40");
  auto learner = Learner(cfg, "ppo");
  auto workers = Workers(cfg);
  ExpectExit(*learner, 0, 90s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  const auto s = Summary();
  EXPECT_TRUE(s["finished"].get<bool>());
  EXPECT_FALSE(s["stalled"].get<bool>());
  EXPECT_EQ(s["version"], 10);
  EXPECT_EQ(s["episodes"], 40);
  EXPECT_EQ(s["updates"], 10);          // one round a version (sync: all four UAVs together)
  EXPECT_EQ(s["resumed_version"], -1);  // a fresh run, not a resume
  EXPECT_EQ(s["incarnation"].get<std::string>().size(), 16u);  // 64 bits in hex
  EXPECT_TRUE(s["reproducible"].get<bool>()) << s.dump();
  EXPECT_EQ(s["fallback_slots"], 0);
  EXPECT_EQ(s["fragment_gaps"], 0);
  EXPECT_EQ(s["accepted"], 40);
  EXPECT_TRUE(s["drops"].empty()) << s.dump();
  ASSERT_EQ(s["senders"].size(), 4u);
  for (const auto& sender : s["senders"]) {
    EXPECT_EQ(sender["accepted"], 10) << sender.dump();
    EXPECT_EQ(sender["last_seq"], 9) << sender.dump();
  }
  EXPECT_EQ(MetricsRows(), 10);
}

// Async mode over DDS (the learner's --async, told to the workers in RunInfo): the workers never
// wait for new weights, the learner updates each UAV once its batch is complete, the run reaches
// its budget, every UAV's worker delivered, and the summary says why the run is not
// reproducible.
TEST_F(Integration, AsyncRunReachesItsBudgetWithEveryUavDelivering) {
  const std::string cfg = Config("episodes: 40");
  auto learner = Learner(cfg, "ppo", {"--async"});
  auto workers = Workers(cfg);
  // Frozen for 1.5 s, the learner publishes no new weights: async workers keep playing (a batch
  // takes milliseconds here), where sync ones would stop within a batch.
  auto batches_played = [&] {
    const std::string log = workers[0]->Log();
    int n = 0;
    for (std::size_t at = log.find("info: batch "); at != std::string::npos;
         at = log.find("info: batch ", at + 1)) {
      ++n;
    }
    return n;
  };
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 1; }, 60s)) << learner->Log();
  learner->Signal(SIGSTOP);
  const int before = batches_played();
  std::this_thread::sleep_for(1500ms);
  const int during = batches_played() - before;
  learner->Signal(SIGCONT);
  EXPECT_GE(during, 4) << workers[0]->Log();
  ExpectExit(*learner, 0, 90s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  const auto s = Summary();
  EXPECT_TRUE(s["finished"].get<bool>());
  EXPECT_GE(s["episodes"].get<int>(), 40) << s.dump();
  EXPECT_FALSE(s["reproducible"].get<bool>());
  EXPECT_EQ(s["not_reproducible_because"], "async mode");
  ASSERT_EQ(s["senders"].size(), 4u) << s.dump();
  for (const auto& sender : s["senders"]) EXPECT_GE(sender["accepted"].get<int>(), 1) << s.dump();
}

// The learner's --sync-lag reaches the workers through RunInfo (their config file does not set
// it): with lag 1 batch b is played with weights version b - 1, which a worker's log
// shows, and the run finishes without a drop.
TEST_F(Integration, LearnersSyncLagReachesTheWorkersThroughRunInfo) {
  const std::string cfg = Config("episodes: 40");
  auto learner = Learner(cfg, "ppo", {"--sync-lag", "1"});
  auto workers = Workers(cfg);
  ExpectExit(*learner, 0, 90s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  const auto s = Summary();
  EXPECT_TRUE(s["finished"].get<bool>());
  EXPECT_EQ(s["version"], 10);
  EXPECT_TRUE(s["drops"].empty()) << s.dump();
  const std::string log = workers[0]->Log();
  auto line_of = [&](const std::string& head) {
    const std::size_t at = log.find(head);
    return at == std::string::npos ? std::string() : log.substr(at, log.find('\n', at) - at);
  };
  EXPECT_NE(line_of("info: batch 2: ").find(" version 0 "), std::string::npos) << log;
  EXPECT_NE(line_of("info: batch 3: ").find(" version 1 "), std::string::npos) << log;
}

// DPPOIL with the expert generator: the expert buffer fills over DDS, then learning proceeds.
TEST_F(Integration, DppoilFillsTheExpertBufferFromTheExpertGenerator) {
  const std::string cfg = Config("episodes: 16");
  auto learner = Learner(cfg, "dppoil");
  auto expert = std::make_unique<Process>(
      std::vector<std::string>{Bin("uavmec_expert"), "--config", cfg, "--run", run_, "--domain",
                               std::to_string(domain_)},
      dir_ + "/expert.log");
  auto workers = Workers(cfg);
  ExpectExit(*learner, 0, 90s, "learner");
  ExpectExit(*expert, 0, 20s, "expert");
  const auto s = Summary();
  EXPECT_EQ(s["version"], 4);
  EXPECT_GE(s["expert_samples"].get<int>(),
            4 * 8 * 10);  // every UAV's buffer: 8 episodes x 10 slots
}

// --max-samples M: the expert generator publishes exactly M pairs per UAV and exits 0 on its
// own, though the learner's buffers (8 episodes x 10 slots a UAV) are far from full.
TEST_F(Integration, ExpertGeneratorStopsAtMaxSamples) {
  const std::string cfg = Config("episodes: 16");
  auto learner = Learner(cfg, "dppoil");  // no workers: it waits for their first batch
  auto expert = std::make_unique<Process>(
      std::vector<std::string>{Bin("uavmec_expert"), "--config", cfg, "--run", run_, "--domain",
                               std::to_string(domain_), "--max-samples", "30"},
      dir_ + "/expert.log");
  ExpectExit(*expert, 0, 30s, "expert");
  EXPECT_NE(expert->Log().find("--max-samples reached"), std::string::npos) << expert->Log();
  learner->Signal(SIGTERM);
  ExpectExit(*learner, 0, 20s, "learner (SIGTERM)");
  EXPECT_EQ(Summary()["expert_samples"], 4 * 30) << Summary().dump();
}

// A worker or expert generator started before any learner gives up after --learner-timeout
// (not the default 30 s) with exit code 4, saying what it waited for.
TEST_F(Integration, WorkerAndExpertGiveUpOnAnAbsentLearnerAfterLearnerTimeout) {
  const std::string cfg = Config("episodes: 16");
  auto worker = Worker(0, 0, cfg, "", {"--learner-timeout", "1"});
  auto expert = std::make_unique<Process>(
      std::vector<std::string>{Bin("uavmec_expert"), "--config", cfg, "--run", run_, "--domain",
                               std::to_string(domain_), "--learner-timeout", "1"},
      dir_ + "/expert.log");
  for (Process* p : {worker.get(), expert.get()}) {
    ExpectExit(*p, 4, 15s, "process without a learner");
    EXPECT_NE(p->Log().find("no RunInfo for run '" + run_ + "'"), std::string::npos) << p->Log();
  }
}

// --max-batches: UAV 3's worker leaves after its second batch with exit code 0, so the sync run
// holds at version 2 with exactly 2 of UAV 3's batches accepted. The learner and the workers run
// with --seed 9 over the file's seed: a worker that dropped its --seed would be refused (3).
TEST_F(Integration, WorkerLeavesAfterMaxBatchesAndSeedOverridesTheFile) {
  const std::string cfg = Config("episodes: 400");
  auto learner = Learner(cfg, "ppo", {"--seed", "9"});
  std::vector<std::unique_ptr<Process>> workers;
  for (int u = 0; u < 3; ++u) workers.push_back(Worker(u, 0, cfg, "", {"--seed", "9"}));
  auto last = Worker(3, 0, cfg, "", {"--seed", "9", "--max-batches", "2"});
  ExpectExit(*last, 0, 60s, "worker with --max-batches 2");
  EXPECT_NE(last->Log().find("played --max-batches 2"), std::string::npos) << last->Log();
  learner->Signal(SIGTERM);
  ExpectExit(*learner, 0, 20s, "learner (SIGTERM)");
  for (auto& w : workers) {
    w->Signal(SIGTERM);
    ExpectExit(*w, 0, 20s, "worker (SIGTERM)");
  }
  const auto s = Summary();
  EXPECT_EQ(s["version"], 2) << s.dump();
  for (const auto& sender : s["senders"]) {
    if (sender["uav"] == 3) {
      EXPECT_EQ(sender["accepted"], 2) << s.dump();
    }
  }
}

// The config a learner would run with the file `cfg` and these flags, from --print-config (which
// exits at once).
config::RunConfig PrintedConfig(const Integration& t, const std::string& cfg,
                                const std::vector<std::string>& flags) {
  std::vector<std::string> argv = {t.Bin("uavmec_learner"), "--config", cfg, "--print-config"};
  argv.insert(argv.end(), flags.begin(), flags.end());
  Process p(argv, t.dir() + "/print.log");
  Integration::ExpectExit(p, 0, 20s, "learner --print-config");
  config::RunConfig c;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(p.Log(), &c)) << p.Log();
  return c;
}

// The learner's command-line overrides land in the config it runs (shown by --print-config,
// which exits at once): each flag sets its own field over the file's.
TEST_F(Integration, LearnerCommandLineOverridesTheirConfigFields) {
  const std::string cfg = Config("episodes: 16");
  auto print = [&](std::vector<std::string> flags) { return PrintedConfig(*this, cfg, flags); };
  const config::RunConfig pipelined =
      print({"--algo", "mappo", "--episodes", "123", "--seed", "7", "--replicas", "3", "--groups",
             "2", "--sync-lag", "1", "--run", "cli-run"});
  EXPECT_EQ(pipelined.run().algorithm(), config::Run::MAPPO);
  EXPECT_EQ(pipelined.run().episodes(), 123);
  EXPECT_EQ(pipelined.run().seed(), 7u);
  EXPECT_EQ(pipelined.run().replicas(), 3);
  EXPECT_EQ(pipelined.run().groups(), 2);
  EXPECT_TRUE(pipelined.run().sync());
  EXPECT_EQ(pipelined.run().sync_lag(), 1);
  EXPECT_EQ(pipelined.run().name(), "cli-run");
  const config::RunConfig async = print({"--async"});
  EXPECT_FALSE(async.run().sync());
  EXPECT_EQ(async.run().episodes(), 16);
}

// (b) kill -9 one worker mid-run and restart it: the run completes, and the restarted worker
// catches up to the current weights (its trajectories keep being accepted to the end).
void KillAndRestartWorker(Integration& t, const std::string& run_extra) {
  const std::string cfg = t.Config("episodes: 160 " + run_extra);
  auto learner = t.Learner(cfg, "ppo");
  auto workers = t.Workers(cfg);
  ASSERT_TRUE(WaitFor([&] { return t.MetricsRows() >= 5; }, 60s)) << learner->Log();
  workers[2]->Signal(SIGKILL);
  ASSERT_TRUE(workers[2]->Wait(5s).has_value());
  const int version_at_kill = t.MetricsRows();
  std::this_thread::sleep_for(1s);
  workers[2] = t.Worker(2, 0, cfg, "_restarted");
  t.ExpectExit(*learner, 0, 100s, "learner");
  for (auto& w : workers) t.ExpectExit(*w, 0, 20s, "worker");
  const auto s = t.Summary();
  EXPECT_EQ(s["version"], 40);
  // Sync mode: every version needs every UAV's batch, so UAV 2's restarted worker delivered the
  // batches of every version after the kill (it caught up), each accepted. With sync_lag 1 the
  // killed worker may have sent one batch ahead, which the restarted one then repeats.
  for (const auto& sender : s["senders"]) {
    if (sender["uav"] == 2) {
      EXPECT_GE(sender["accepted"].get<int>(), 40 - version_at_kill - 2) << s.dump();
    }
  }
}

TEST_F(Integration, KilledWorkerRestartsAndCatchesUp) { KillAndRestartWorker(*this, ""); }
TEST_F(Integration, KilledWorkerRestartsAndCatchesUpWhenPipelined) {
  KillAndRestartWorker(*this, "sync_lag: 1");
}

const checkpoint::Network& NetworkNamed(const checkpoint::Agent& agent, const std::string& name) {
  for (const auto& net : agent.networks()) {
    if (net.name() == name) return net;
  }
  ADD_FAILURE() << "checkpoint has no network named " << name;
  return agent.networks(0);
}

// (c) SIGTERM the learner, start it again with --resume: version, Adam moments and normalisers
// continue from the checkpoint.
void ResumeLearner(Integration& t, const std::string& run_extra) {
  const std::string cfg = t.Config("episodes: 80 " + run_extra);
  const std::string out = t.dir() + "/run";
  auto learner = t.Learner(cfg, "ppo");
  auto workers = t.Workers(cfg);
  ASSERT_TRUE(WaitFor([&] { return t.MetricsRows() >= 6; }, 60s)) << learner->Log();
  learner->Signal(SIGTERM);
  t.ExpectExit(*learner, 0, 20s, "learner (SIGTERM)");
  const checkpoint::Checkpoint at_stop = rl::ReadCheckpointFile(out + "/latest.ckpt");
  const std::int64_t v = at_stop.version();
  ASSERT_GE(v, 6);
  ASSERT_LT(v, 20);
  // The critic takes every step (epochs x minibatches per update); the policies may stop an
  // update early on target-KL, so their counts are only bounded.
  EXPECT_EQ(NetworkNamed(at_stop.agents(1), "critic").adam().step(), v * 10 * 4);
  const std::int64_t flight_steps_at_stop = NetworkNamed(at_stop.agents(1), "flight").adam().step();
  EXPECT_GT(flight_steps_at_stop, 0);
  EXPECT_LE(flight_steps_at_stop, v * 10 * 4);
  EXPECT_DOUBLE_EQ(at_stop.agents(1).obs_stats().count(), v * 4 * 10);

  auto resumed = t.Learner(cfg, "ppo", {"--resume", out});
  t.ExpectExit(*resumed, 0, 90s, "resumed learner");
  for (auto& w : workers) t.ExpectExit(*w, 0, 20s, "worker");
  const checkpoint::Checkpoint end = rl::ReadCheckpointFile(out + "/latest.ckpt");
  EXPECT_EQ(end.version(), 20);
  // Had the optimiser or the normaliser restarted, these would count only the resumed updates.
  EXPECT_EQ(NetworkNamed(end.agents(1), "critic").adam().step(), 20 * 10 * 4);
  // The flight policy's Adam continued too: at least one step per resumed update on top.
  EXPECT_GE(NetworkNamed(end.agents(1), "flight").adam().step(), flight_steps_at_stop + (20 - v));
  EXPECT_DOUBLE_EQ(end.agents(1).obs_stats().count(), 20 * 4 * 10);
  EXPECT_EQ(end.counters().episodes(), 80);
  EXPECT_EQ(t.MetricsRows(), 20);  // the resumed learner appended to the same metrics.csv
}

TEST_F(Integration, LearnerResumesVersionOptimiserAndNormalisers) { ResumeLearner(*this, ""); }
TEST_F(Integration, LearnerResumesWhenPipelined) { ResumeLearner(*this, "sync_lag: 1"); }

// (d) Sync mode: the same seed gives bit-identical weights, another seed does not; and the DDS
// run equals the in-process driver on the same config.
TEST_F(Integration, SyncRunsAreBitReproducible) {
  std::vector<std::string> hashes;
  for (const char* seed : {"7", "7", "8"}) {
    const std::string cfg = Config(std::string("episodes: 24 seed: ") + seed, "",
                                   std::string("config_") + seed + ".pbtxt");
    const std::string out = dir_ + "/run_" + std::to_string(hashes.size());
    auto learner = Learner(cfg, "ppo", {}, out);
    auto workers = Workers(cfg);
    ExpectExit(*learner, 0, 90s, "learner");
    for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
    hashes.push_back(WeightsHash(out + "/latest.ckpt"));
  }
  EXPECT_EQ(hashes[0], hashes[1]);
  EXPECT_NE(hashes[0], hashes[2]);
  // The in-process driver on the same config and seed.
  Process inprocess({Bin("uavmec_learner"), "--inprocess", "--quiet", "--config",
                     dir_ + "/config_7.pbtxt", "--algo", "ppo", "--out", dir_ + "/inprocess"},
                    dir_ + "/inprocess.log");
  ExpectExit(inprocess, 0, 60s, "in-process learner");
  EXPECT_EQ(WeightsHash(dir_ + "/inprocess/latest.ckpt"), hashes[0]);
}

// (d') Pipelined sync (run.sync_lag 1: workers play batch b + 1 while the learner updates on b) is
// just as reproducible: the DDS run equals the in-process driver's, and differs from lag 0's.
TEST_F(Integration, PipelinedSyncRunEqualsTheInProcessDriver) {
  const std::string cfg = Config("episodes: 24 seed: 7 sync_lag: 1");
  const std::string strict = Config("episodes: 24 seed: 7", "", "strict.pbtxt");
  auto learner = Learner(cfg, "ppo", {}, dir_ + "/dds");
  auto workers = Workers(cfg);
  ExpectExit(*learner, 0, 90s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  const auto s = Summary(dir_ + "/dds");
  EXPECT_EQ(s["version"], 6);
  EXPECT_EQ(s["drops"].size(), 0u) << s.dump();
  for (const auto& [config, out] : {std::pair{cfg, "/inprocess"}, std::pair{strict, "/strict"}}) {
    Process inprocess({Bin("uavmec_learner"), "--inprocess", "--quiet", "--config", config,
                       "--algo", "ppo", "--out", dir_ + out},
                      dir_ + out + ".log");
    ExpectExit(inprocess, 0, 60s, "in-process learner");
  }
  const std::string dds = WeightsHash(dir_ + "/dds/latest.ckpt");
  EXPECT_EQ(WeightsHash(dir_ + "/inprocess/latest.ckpt"), dds);
  EXPECT_NE(WeightsHash(dir_ + "/strict/latest.ckpt"), dds);
}

// SIGTERM (reproduce.sh stopping a cell; Ctrl-C sends SIGINT, the same flag) ends an in-process
// run between rounds with the checkpoint of its last update and exit 0; resumed to a budget, the
// run ends with the weights of one that was never stopped.
TEST_F(Integration, InProcessRunStoppedBySigtermResumesToTheUninterruptedWeights) {
  const std::string cfg = Config("episodes: 1000000 seed: 5");
  const std::string stopped = dir_ + "/stopped";
  Process run({Bin("uavmec_learner"), "--inprocess", "--quiet", "--config", cfg, "--algo", "ppo",
               "--out", stopped},
              dir_ + "/stopped.log");
  auto rows = [&] {
    std::ifstream in(stopped + "/metrics.csv");
    int n = 0;
    for (std::string line; std::getline(in, line);) ++n;
    return n - 1;
  };
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (rows() < 3 && run.running() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
    run.Wait(0ms);
  }
  ASSERT_GE(rows(), 3) << run.Log();
  run.Signal(SIGTERM);
  ExpectExit(run, 0, 10s, "in-process learner after SIGTERM");
  EXPECT_NE(run.Log().find("stopped by signal"), std::string::npos) << run.Log();
  const std::int64_t at = rl::ReadCheckpointFile(stopped + "/latest.ckpt").counters().episodes();
  EXPECT_GE(at, 3 * 4);  // three rounds of 4 replicas at least
  EXPECT_LT(at, 1000000);

  const std::string budget = std::to_string(at + 8);
  Process resumed({Bin("uavmec_learner"), "--inprocess", "--quiet", "--resume", stopped,
                   "--episodes", budget, "--out", stopped},
                  dir_ + "/resumed.log");
  ExpectExit(resumed, 0, 60s, "resumed in-process learner");
  Process straight({Bin("uavmec_learner"), "--inprocess", "--quiet", "--config", cfg, "--algo",
                    "ppo", "--episodes", budget, "--out", dir_ + "/straight"},
                   dir_ + "/straight.log");
  ExpectExit(straight, 0, 60s, "uninterrupted in-process learner");
  EXPECT_EQ(WeightsHash(stopped + "/latest.ckpt"), WeightsHash(dir_ + "/straight/latest.ckpt"));
  // The resumed driver starts at the resumed version's batch: one restarting at batch 0 ends
  // with the same weights (the learner drops the replayed batches as stale) but counts drops.
  const auto resumed_counters = rl::ReadCheckpointFile(stopped + "/latest.ckpt").counters();
  EXPECT_EQ(resumed_counters.episodes(), at + 8);
  EXPECT_TRUE(resumed_counters.drops().empty()) << resumed_counters.DebugString();
}

// (e) A worker whose config differs from the learner's refuses to start, naming the difference.
// (d'') MAPPO's centralised critic joins the N workers' trajectories at the learner, with no wire
// change: the DDS run equals the in-process driver's bit for bit, with two worlds.
TEST_F(Integration, MappoSyncRunEqualsTheInProcessDriver) {
  const std::string cfg = Config("episodes: 24 seed: 5 groups: 2 algorithm: MAPPO");
  auto learner = Learner(cfg, "mappo", {}, dir_ + "/dds");
  auto workers = Workers(cfg, 2);
  ExpectExit(*learner, 0, 90s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  EXPECT_EQ(Summary(dir_ + "/dds")["drops"].size(), 0u);
  Process inprocess({Bin("uavmec_learner"), "--inprocess", "--quiet", "--config", cfg, "--out",
                     dir_ + "/inprocess"},
                    dir_ + "/inprocess.log");
  ExpectExit(inprocess, 0, 60s, "in-process learner");
  const auto dds = rl::ReadCheckpointFile(dir_ + "/dds/latest.ckpt");
  EXPECT_EQ(dds.algo(), "mappo");
  EXPECT_EQ(dds.algorithm_state().networks_size(), 1);
  EXPECT_EQ(WeightsHash(dir_ + "/inprocess/latest.ckpt"), WeightsHash(dir_ + "/dds/latest.ckpt"));
}

// (d3) DDPG and MADDPG: the workers learn the deterministic actor from RunInfo, explore with
// noise from the (seed, episode, uav) streams, and the run still equals the in-process driver.
TEST_F(Integration, OffPolicySyncRunsEqualTheInProcessDriver) {
  for (const char* algo : {"ddpg", "maddpg"}) {
    SCOPED_TRACE(algo);
    const std::string tag = algo;
    const std::string cfg = Config(
        "episodes: 24 seed: 3 algorithm: " + std::string(tag == "ddpg" ? "DDPG" : "MADDPG") +
            " } exploration { warmup_transitions: 80 } ddpg { minibatch: 32 maddpg_minibatch: 32 ",
        "", tag + ".pbtxt");
    auto learner = Learner(cfg, algo, {}, dir_ + "/dds_" + tag);
    auto workers = Workers(cfg);
    ExpectExit(*learner, 0, 90s, "learner");
    for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
    EXPECT_EQ(Summary(dir_ + "/dds_" + tag)["drops"].size(), 0u);
    Process inprocess({Bin("uavmec_learner"), "--inprocess", "--quiet", "--config", cfg, "--out",
                       dir_ + "/inprocess_" + tag},
                      dir_ + "/inprocess_" + tag + ".log");
    ExpectExit(inprocess, 0, 60s, "in-process learner");
    const auto dds = rl::ReadCheckpointFile(dir_ + "/dds_" + tag + "/latest.ckpt");
    EXPECT_EQ(dds.algo(), tag);
    EXPECT_GT(dds.agents(0).networks(0).adam().step(), 0);  // it learned, past the warm-up
    EXPECT_EQ(WeightsHash(dir_ + "/inprocess_" + tag + "/latest.ckpt"),
              WeightsHash(dir_ + "/dds_" + tag + "/latest.ckpt"));
  }
}

TEST_F(Integration, MismatchingWorkerConfigIsRefused) {
  const std::string cfg = Config("episodes: 400");
  const std::string other = Config("episodes: 400", "num_sds: 50", "other.pbtxt");
  auto learner = Learner(cfg, "ppo");
  auto worker = Worker(0, 0, other);
  const auto rc = worker->Wait(30s);
  ASSERT_TRUE(rc.has_value()) << worker->Log();
  EXPECT_EQ(*rc, 3) << worker->Log();
  EXPECT_NE(worker->Log().find("scenario.num_sds"), std::string::npos) << worker->Log();
  learner->Signal(SIGTERM);
  ExpectExit(*learner, 0, 20s, "learner");
}

// (f) A test publisher plays the workers' part and mixes malformed Trajectory samples with good
// ones: the learner never crashes, drops and counts every bad one, and learns from the good.
TEST_F(Integration, MalformedTrajectoriesAreDroppedAndCounted) {
  // A budget of 4 versions of which the publisher plays 3, so the learner is still listening when
  // the last message arrives; it is stopped by SIGTERM once its status has counted everything.
  const std::string cfg_path = Config("episodes: 16");
  const config::RunConfig cfg = config::LoadConfigFile(cfg_path);
  const sim::SimParams p = config::ToSimParams(cfg);
  const sim::Layout layout = sim::Layout::Generate(p);
  auto learner = Learner(cfg_path, "ppo");

  transport::RunSession session(run_, domain_);
  // Every UAV's weights: each lives in its UAV's partition (protocol 6).
  const transport::Subscriber every_uav(session.participant(), transport::RunAndStreams{run_});
  transport::Reader<uavmec_PolicyWeights> weights_reader(every_uav);
  transport::Writer<uavmec_Trajectory> writer(session.publisher());
  ASSERT_TRUE(writer.WaitForMatch(DDS_SECS(30))) << learner->Log();
  std::vector<rl::Actor> actors;
  for (int u = 0; u < 4; ++u) actors.emplace_back(p.ObsDim(), p.AllocDim(), 32, 2);
  std::vector<std::int64_t> have(4, -1);
  std::map<std::string, int> sent_bad;
  // One fragment_seq sequence per (group, uav) key, over every message sent under that key, as a
  // real sender numbers them.
  std::map<std::pair<int, int>, std::uint32_t> next_seq;
  // Writes t (spoilt at the DDS level by `spoil`, if given) and returns its fragment_seq; with
  // `again` it re-sends that seq: a duplicate.
  auto write = [&](const rl::Trajectory& t,
                   const std::function<void(uavmec_Trajectory*)>& spoil = nullptr,
                   std::optional<std::uint32_t> again = std::nullopt) {
    transport::TrajectoryScratch keep;
    uavmec_Trajectory s;
    std::memset(&s, 0, sizeof s);
    transport::BindTrajectory(t, run_, &keep, &s);
    s.fragment_seq = again ? *again : next_seq[{t.group, t.uav}]++;
    if (spoil) spoil(&s);
    writer.Write(s);
    return s.fragment_seq;
  };
  for (std::int64_t v = 0; v < 3; ++v) {
    // The weights of version v for every UAV.
    ASSERT_TRUE(WaitFor(
        [&] {
          weights_reader.Take([&](const uavmec_PolicyWeights& w, const dds_sample_info_t& info) {
            if (!info.valid_data || w.uav >= 4 || w.version < v) return;
            actors[w.uav].ImportWeights(transport::ToWeights(w));
            have[w.uav] = w.version;
          });
          return std::all_of(have.begin(), have.end(), [&](std::int64_t h) { return h >= v; });
        },
        30s))
        << learner->Log();
    // One good batch per UAV, played as a worker would.
    sim::World world(p, layout, 4);
    const std::int64_t first = rl::BatchFirstEpisode(v, 1, 0, 0, 4);
    world.Reset(cfg.run().seed(), first);
    std::vector<rl::TrajectoryRecorder> rec;
    std::vector<Rng> rng;
    for (int u = 0; u < 4; ++u) {
      rec.emplace_back(u, 4, p.slots, p.ObsDim(), p.AllocDim());
      rec.back().Begin(0, first, v, 0);
      rng.emplace_back(rl::SamplingSeed(cfg.run().seed(), first, u));
    }
    rl::PlayRecorded(world, actors, rng.data(), rec.data());
    const rl::Trajectory& good = rec[0].trajectory();

    // The bad ones first, each from a sender slot of its own so no good fragment_seq is spent.
    // Inconsistent lengths cannot even be bound from an rl::Trajectory: spoil the DDS sample.
    write(good, [](uavmec_Trajectory* t) { t->obs_dim -= 1; }), ++sent_bad["dims"];
    std::vector<float> longer(good.obs);
    longer.resize(longer.size() + 5, 0.0f);  // longer than steps x obs_dim, within the IDL bound
    write(good,
          [&](uavmec_Trajectory* t) {
            t->obs._buffer = longer.data();
            t->obs._length = t->obs._maximum = static_cast<std::uint32_t>(longer.size());
          }),
        ++sent_bad["dims"];
    write(good, [](uavmec_Trajectory* t) { t->steps += 1; }), ++sent_bad["dims"];
    rl::Trajectory nan_obs = good;
    nan_obs.obs[17] = std::nanf("");
    write(nan_obs), ++sent_bad["non_finite"];
    rl::Trajectory inf_reward = good;
    inf_reward.reward[3] = INFINITY;
    write(inf_reward), ++sent_bad["non_finite"];
    rl::Trajectory bad_uav = good;
    bad_uav.uav = 9;
    write(bad_uav), ++sent_bad["range"];
    rl::Trajectory bad_group = good;
    bad_group.group = 5;
    write(bad_group), ++sent_bad["group"];
    rl::Trajectory future = good;
    future.policy_version = v + 1000;
    write(future), ++sent_bad["future"];
    // The good ones, then each again: a duplicate fragment_seq of the same writer. UAV u's say
    // u + 1 fallback slots, so the learner's per-sender count is a sum over its three batches;
    // UAV 0's last one says version 1, within ppo.max_policy_lag: the last round's lags are
    // 1, 0, 0, 0 (mean 0.25, max 1).
    for (int u = 0; u < 4; ++u) {
      const auto mark = [u, v](uavmec_Trajectory* t) {
        t->fallback_slots = u + 1;
        if (u == 0 && v == 2) t->policy_version = 1;
      };
      const std::uint32_t seq = write(rec[u].trajectory(), mark);
      write(rec[u].trajectory(), mark, seq), ++sent_bad["duplicate"];
    }
  }
  transport::Reader<uavmec_LearnerStatus> status_reader(session.subscriber());
  int sent = 0;
  for (const auto& [cause, n] : sent_bad) sent += n;
  std::uint32_t lag_max = 0;
  float lag_mean = -1;
  EXPECT_TRUE(WaitFor(
      [&] {
        bool all = false;
        status_reader.Take([&](const uavmec_LearnerStatus& st, const dds_sample_info_t& info) {
          if (!info.valid_data) return;
          const int counted = st.dropped_dims + st.dropped_non_finite + st.dropped_range +
                              st.dropped_future + st.dropped_duplicate;
          if (st.version == 3 && counted == sent) {
            all = true;
            lag_max = st.policy_lag_max;
            lag_mean = st.policy_lag_mean;
          }
        });
        return all;
      },
      30s))
      << learner->Log();
  EXPECT_EQ(lag_max, 1u);
  EXPECT_FLOAT_EQ(lag_mean, 0.25f);
  learner->Signal(SIGTERM);
  ExpectExit(*learner, 0, 30s, "learner");
  const auto s = Summary();
  EXPECT_EQ(s["version"], 3) << s.dump();
  EXPECT_EQ(s["accepted"], 12) << s.dump();
  int dropped = 0;
  for (const auto& [cause, n] : s["drops"].items()) dropped += n.get<int>();
  EXPECT_EQ(dropped, sent) << s.dump();
  EXPECT_EQ(s["drops"].value("duplicate", 0), sent_bad["duplicate"]) << s.dump();
  EXPECT_EQ(s["drops"].value("non_finite", 0), sent_bad["non_finite"]) << s.dump();
  EXPECT_EQ(s["drops"].value("future", 0), sent_bad["future"]) << s.dump();
  EXPECT_EQ(s["drops"].value("dims", 0), sent_bad["dims"]) << s.dump();
  EXPECT_EQ(s["fragment_gaps"], 0) << s.dump();
  EXPECT_EQ(s["fallback_slots"], 3 * (1 + 2 + 3 + 4)) << s.dump();
  int good_senders = 0;
  for (const auto& sender : s["senders"]) {
    if (sender["group"] != 0 || sender["accepted"] != 3) continue;
    ++good_senders;
    EXPECT_EQ(sender["fallback_slots"], 3 * (sender["uav"].get<int>() + 1)) << sender.dump();
  }
  EXPECT_EQ(good_senders, 4) << s.dump();
}

// Two worlds from the learner's --groups over a file that says one, played by workers whose
// file says run.replicas 2: each worker adopts the learner's E and groups (RunInfo) before
// comparing configs, so all eight join; one started with --replicas 2 (not the learner's 4) is
// refused with exit 3, naming both. Before any has
// joined, LearnerStatus names the missing senders of batch 0 as group x N + uav, 0..7; a worker
// of group 2 (not below the run's 2) is refused; the finished status counts the 16 accepted
// trajectories (2 versions x 2 groups x 4 UAVs).
TEST_F(Integration, TwoGroupsFromTheLearnersCommandLineAndTheWorkersOwnReplicas) {
  const std::string cfg = Config("episodes: 16");
  std::string text = kSmall;
  text.replace(text.find("replicas: 4"), 11, "replicas: 2");
  const std::string worker_cfg = dir() + "/worker.pbtxt";
  std::ofstream(worker_cfg) << text << "episodes: 16 } scenario { slots: 10 }\n";
  transport::RunSession session(run_, domain_);
  transport::Reader<uavmec_LearnerStatus> status_reader(session.subscriber());
  auto learner = Learner(cfg, "ppo", {"--groups", "2"});
  std::set<std::uint32_t> missing;
  ASSERT_TRUE(WaitFor(
      [&] {
        status_reader.Take([&](const uavmec_LearnerStatus& st, const dds_sample_info_t& info) {
          if (!info.valid_data || st.waiting_batch != 0) return;
          const auto m = transport::View(st.missing);
          missing = std::set<std::uint32_t>(m.begin(), m.begin() + m.size);
        });
        return missing.size() == 8;
      },
      30s))
      << learner->Log();
  EXPECT_EQ(missing, (std::set<std::uint32_t>{0, 1, 2, 3, 4, 5, 6, 7}));

  auto stray = Worker(0, 2, worker_cfg, "_stray");
  ExpectExit(*stray, 3, 30s, "worker of group 2");
  EXPECT_NE(stray->Log().find("--group 2 is not below the run's 2 groups"), std::string::npos)
      << stray->Log();
  auto other_e = Worker(1, 0, worker_cfg, "_other_e", {"--replicas", "2"});
  ExpectExit(*other_e, 3, 30s, "worker with --replicas 2");
  EXPECT_NE(other_e->Log().find("--replicas 2 differs from the learner's 4"), std::string::npos)
      << other_e->Log();

  auto workers = Workers(worker_cfg, 2);
  std::int64_t trajectories = -1;
  EXPECT_TRUE(WaitFor(
      [&] {
        status_reader.Take([&](const uavmec_LearnerStatus& st, const dds_sample_info_t& info) {
          if (info.valid_data && st.finished) trajectories = st.trajectories;
        });
        return trajectories >= 0;
      },
      90s))
      << learner->Log();
  EXPECT_EQ(trajectories, 16);
  ExpectExit(*learner, 0, 30s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  const auto s = Summary();
  EXPECT_EQ(s["version"], 2) << s.dump();
  EXPECT_EQ(s["accepted"], 16) << s.dump();
  ASSERT_EQ(s["senders"].size(), 8u) << s.dump();
  for (const auto& sender : s["senders"]) EXPECT_EQ(sender["accepted"], 2) << sender.dump();
}

// The generator's own file says run.replicas 2 and a buffer of 2 episodes: it adopts the
// learner's E from RunInfo and sends the learner's buffer of 8 episodes (gail is left out of the
// rollout hash, so the learner's config text is the one that counts), exactly once. Before it
// joins, LearnerStatus reports an empty buffer of 4 UAVs x 8 episodes x 10 slots, then a full one.
TEST_F(Integration, ExpertGeneratorTakesTheLearnersReplicasAndBufferSize) {
  const std::string cfg = Config("episodes: 16");
  std::string text = kSmall;
  text.replace(text.find("expert_buffer_episodes: 8"), 25, "expert_buffer_episodes: 2");
  text.replace(text.find("replicas: 4"), 11, "replicas: 2");
  const std::string expert_cfg = dir() + "/expert.pbtxt";
  std::ofstream(expert_cfg) << text << "episodes: 16 } scenario { slots: 10 }\n";
  transport::RunSession session(run_, domain_);
  transport::Reader<uavmec_LearnerStatus> status_reader(session.subscriber());
  auto learner = Learner(cfg, "dppoil");  // no workers: it waits for their first batch
  std::int64_t samples = -1, capacity = -1;
  bool full = false;
  auto poll = [&] {
    status_reader.Take([&](const uavmec_LearnerStatus& st, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      samples = st.expert_samples;
      capacity = st.expert_capacity;
      full = st.expert_full;
    });
  };
  ASSERT_TRUE(WaitFor(
      [&] {
        poll();
        return capacity > 0;
      },
      30s))
      << learner->Log();
  EXPECT_EQ(capacity, 4 * 8 * 10);
  EXPECT_EQ(samples, 0);
  EXPECT_FALSE(full);
  auto expert = std::make_unique<Process>(
      std::vector<std::string>{Bin("uavmec_expert"), "--config", expert_cfg, "--run", run_,
                               "--domain", std::to_string(domain_)},
      dir_ + "/expert.log");
  ExpectExit(*expert, 0, 30s, "expert");
  EXPECT_NE(expert->Log().find("done after 8 episodes"), std::string::npos) << expert->Log();
  EXPECT_TRUE(WaitFor(
      [&] {
        poll();
        return full;
      },
      10s));
  EXPECT_EQ(samples, 4 * 8 * 10);
  learner->Signal(SIGTERM);
  ExpectExit(*learner, 0, 20s, "learner (SIGTERM)");
  const auto s = Summary();
  EXPECT_EQ(s["expert_samples"], 4 * 8 * 10) << s.dump();
  EXPECT_FALSE(s["drops"].contains("expert_overflow")) << s.dump();
}

// 0 is a value of --sync-lag too, not "unset": it overrides a file's 1.
TEST_F(Integration, LearnerSyncLagZeroOverridesAFilesOne) {
  const std::string cfg = Config("episodes: 16 sync_lag: 1");
  auto lag = [&](std::vector<std::string> flags) {
    return PrintedConfig(*this, cfg, flags).run().sync_lag();
  };
  EXPECT_EQ(lag({}), 1);
  EXPECT_EQ(lag({"--sync-lag", "0"}), 0);
}

// A well-formed trajectory of group 1 in a run of 1 group names no sender (the first index past
// the range): the learner drops it as "range" before it keeps any bookkeeping for it.
TEST_F(Integration, ATrajectoryOfTheGroupPastTheLastIsNoSender) {
  const std::string cfg_path = Config("episodes: 16");
  const config::RunConfig cfg = config::LoadConfigFile(cfg_path);
  const sim::SimParams p = config::ToSimParams(cfg);
  auto learner = Learner(cfg_path, "ppo");
  transport::RunSession session(run_, domain_);
  transport::Writer<uavmec_Trajectory> writer(session.publisher());
  transport::Reader<uavmec_LearnerStatus> status_reader(session.subscriber());
  ASSERT_TRUE(writer.WaitForMatch(DDS_SECS(30))) << learner->Log();
  sim::World world(p, sim::Layout::Generate(p), 4);
  world.Reset(cfg.run().seed(), 0);
  std::vector<rl::Actor> actors;
  std::vector<rl::TrajectoryRecorder> rec;
  std::vector<Rng> rng;
  for (int u = 0; u < 4; ++u) {
    actors.emplace_back(p.ObsDim(), p.AllocDim(), 32, 2);
    rec.emplace_back(u, 4, p.slots, p.ObsDim(), p.AllocDim());
    rec.back().Begin(1, 0, 0, 0);
    rng.emplace_back(rl::SamplingSeed(cfg.run().seed(), 0, u));
  }
  rl::PlayRecorded(world, actors, rng.data(), rec.data());
  transport::TrajectoryScratch keep;
  uavmec_Trajectory s;
  std::memset(&s, 0, sizeof s);
  transport::BindTrajectory(rec[0].trajectory(), run_, &keep, &s);
  writer.Write(s);
  EXPECT_TRUE(WaitFor(
      [&] {
        bool counted = false;
        status_reader.Take([&](const uavmec_LearnerStatus& st, const dds_sample_info_t& info) {
          counted = counted || (info.valid_data && st.dropped_range == 1);
        });
        return counted;
      },
      30s))
      << learner->Log();
  learner->Signal(SIGTERM);
  ExpectExit(*learner, 0, 20s, "learner (SIGTERM)");
  const auto summary = Summary();
  EXPECT_EQ(summary["drops"], nlohmann::json({{"range", 1}})) << summary.dump();
  EXPECT_TRUE(summary["senders"].empty()) << summary.dump();
}

}  // namespace
}  // namespace uavmec
