// Faults, tried as an operator and as an outsider would: the learner killed -9 and resumed (in a
// loop), a second learner on the same run, a learner that stalls or freezes past the DDS lease, a
// peer whose positions arrive late. (A stranger in the run's partition: contest_test.cc.) The real
// processes over real DDS, on the loopback profile.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "config/config.h"
#include "fixture.h"
#include "rl/checkpoint_io.h"

namespace uavmec {
namespace {

using testing::Process;
using testing::WaitFor;

std::unique_ptr<Process> Expert(Integration& t, const std::string& cfg, const std::string& tag) {
  std::vector<std::string> argv = {t.Bin("uavmec_expert"), "--config", cfg};
  for (auto& a : t.Common()) argv.push_back(a);
  return std::make_unique<Process>(argv, t.dir() + "/expert" + tag + ".log");
}

// kill -9 of the learner at random moments, three times in one run of 1,000 versions, each followed
// by a resume with only the learner restarted: the workers follow the new incarnation and play the
// batch it needs, the DPPOIL expert buffer comes back with the checkpoint (the expert generator
// exited long before), and a temp file left by a killed checkpoint write is removed.
TEST_F(Integration, LearnerKilledAtRandomMomentsResumesAndFinishes) {
  // 1,000 versions of 4 episodes. A resumed learner whose workers have switched runs ~200
  // versions a second here, so a shorter run (it was 100 versions) could end inside one kill
  // round's random sleep, leaving the next round nothing to kill.
  const std::string cfg = Config("episodes: 4000");
  const std::string out = dir() + "/run";
  auto learner = Learner(cfg, "dppoil");
  auto expert = Expert(*this, cfg, "");
  auto workers = Workers(cfg);
  ExpectExit(*expert, 0, 60s, "expert (exits once the buffer is full)");
  const unsigned seed = std::random_device{}();
  std::mt19937 rng(seed);
  SCOPED_TRACE("kill moments drawn with seed " + std::to_string(seed));
  std::vector<std::int64_t> resumed_at;
  for (int attempt = 0; attempt < 3; ++attempt) {
    // A checkpoint to resume from, then a random number of further updates (1-6 metrics rows:
    // at least one, so that each incarnation is seen to work before it is killed).
    const int rows = MetricsRows();
    const int more = 1 + static_cast<int>(rng() % 6);
    ASSERT_TRUE(WaitFor(
        [&] {
          return std::filesystem::exists(out + "/latest.ckpt") && MetricsRows() >= rows + more;
        },
        60s))
        << learner->Log();
    std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 400));
    const pid_t killed = learner->pid();
    learner->Signal(SIGKILL);
    ASSERT_TRUE(learner->Wait(5s).has_value());
    // What a kill in the middle of a checkpoint write leaves behind.
    const std::string stale = out + "/latest.ckpt.tmp." + std::to_string(killed);
    std::ofstream(stale) << "half a checkpoint";
    resumed_at.push_back(rl::ReadCheckpointFile(out + "/latest.ckpt").version());
    learner = Learner(cfg, "dppoil", {"--resume", out});
    ASSERT_TRUE(WaitFor([&] { return !std::filesystem::exists(stale); }, 20s))
        << "the stale temp file was not removed; learner log:\n"
        << learner->Log();
    EXPECT_TRUE(WaitFor([&] { return Contains(learner->Log(), "resumed from"); }, 10s))
        << learner->Log();
  }
  // Resumed at a few versions, it trains nearly the whole run: ~140 s under the sanitizers on a
  // loaded 2-core machine.
  ExpectExit(*learner, 0, 300s, "last resumed learner");
  for (auto& w : workers) ExpectExit(*w, 0, 30s, "worker");
  const auto s = Summary();
  EXPECT_TRUE(s["finished"].get<bool>()) << s.dump();
  EXPECT_EQ(s["version"], 1000) << s.dump();
  EXPECT_EQ(s["resumed_version"], resumed_at.back()) << s.dump();
  // The resumed learners never waited for an expert: the buffer was in the checkpoint.
  EXPECT_FALSE(Contains(learner->Log(), "the expert buffer")) << learner->Log();
  for (auto& w : workers) {
    EXPECT_TRUE(Contains(w->Log(), "following learner")) << w->Log();
    EXPECT_FALSE(Contains(w->Log(), "is gone: no LearnerStatus")) << w->Log();
  }
}

// A second learner started on the run's name while the first is alive refuses to start and
// names the first (its host and pid), so the workers are never taken over by accident.
TEST_F(Integration, SecondLearnerOnTheSameRunRefusesNamingTheFirst) {
  const std::string cfg = Config("episodes: 40");
  auto first = Learner(cfg, "ppo", {}, dir() + "/first");
  ASSERT_TRUE(WaitFor([&] { return Contains(first->Log(), "incarnation"); }, 30s)) << first->Log();
  auto second = Learner(cfg, "ppo", {}, dir() + "/second");
  ExpectExit(*second, 6, 30s, "second learner");
  const std::string log = second->Log();
  EXPECT_TRUE(Contains(log, "another learner is running run '" + run_ + "'")) << log;
  EXPECT_TRUE(Contains(log, "learner@")) << log;
  EXPECT_TRUE(Contains(log, ":" + std::to_string(first->pid()))) << log;
  EXPECT_TRUE(first->running());
  // The first carries on: its workers can still join and finish.
  auto workers = Workers(cfg);
  ExpectExit(*first, 0, 90s, "first learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
}

// run.stall_timeout_s: a learner that gets nothing says what it waits for every few seconds, and
// gives up after the timeout with a checkpoint and exit code 5 (the summary says why).
TEST_F(Integration, StalledLearnerSaysWhatItWaitsForAndGivesUpWithACheckpoint) {
  const std::string cfg = Config("episodes: 40 stall_timeout_s: 6");
  auto learner = Learner(cfg, "ppo");
  ExpectExit(*learner, 5, 30s, "learner without workers");
  const std::string log = learner->Log();
  EXPECT_TRUE(Contains(log, "waiting 5 s for batch 0 from group 0 uav 0, group 0 uav 1")) << log;
  EXPECT_TRUE(Contains(log, "stalled")) << log;
  EXPECT_TRUE(std::filesystem::exists(dir() + "/run/latest.ckpt"));
  const auto s = Summary();
  EXPECT_FALSE(s["finished"].get<bool>());
  EXPECT_TRUE(s["stalled"].get<bool>());
  EXPECT_TRUE(Contains(s["waiting_for"].get<std::string>(), "group 0 uav 3")) << s.dump();
}

// run.stall_timeout_s is the learner's (not part of the rollout hash, so a worker's file need not
// say it; here it does not): UAV 3's worker leaves after its first batch, the learner waits for
// its second, and the other workers, which wait for the weights of their next batch, give up
// after the learner's 5 s with exit code 5, naming the setting, as the learner does.
TEST_F(Integration, WorkersGiveUpAfterTheLearnersStallTimeout) {
  const std::string learner_cfg = Config("episodes: 400 stall_timeout_s: 5", "", "learner.pbtxt");
  const std::string worker_cfg = Config("episodes: 400");
  auto learner = Learner(learner_cfg, "ppo");
  std::vector<std::unique_ptr<Process>> workers;
  for (int u = 0; u < 3; ++u) workers.push_back(Worker(u, 0, worker_cfg));
  auto last = Worker(3, 0, worker_cfg, "", {"--max-batches", "1"});
  ExpectExit(*last, 0, 60s, "worker with --max-batches 1");
  for (auto& w : workers) {
    ExpectExit(*w, 5, 30s, "worker of a stalled learner");
    EXPECT_TRUE(Contains(w->Log(), "(run.stall_timeout_s) for weights version")) << w->Log();
  }
  ExpectExit(*learner, 5, 30s, "stalled learner");
}

// A learner frozen (SIGSTOP) for longer than the DDS participant lease: the workers do not exit,
// they say what they wait for, and when it comes back it is the same learner (the same
// incarnation: no replay, no takeover); whatever was lost meanwhile is re-sent on its word, and
// the run finishes.
TEST_F(Integration, LearnerFrozenPastTheLeaseIsWaitedForAndRejoined) {
  const std::string cfg = Config("episodes: 80");
  auto learner = Learner(cfg, "ppo");
  auto workers = Workers(cfg);
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 3; }, 60s)) << learner->Log();
  learner->Signal(SIGSTOP);
  std::this_thread::sleep_for(13s);
  for (auto& w : workers) ASSERT_TRUE(w->running()) << w->Log();
  learner->Signal(SIGCONT);
  ExpectExit(*learner, 0, 90s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  EXPECT_EQ(Summary()["version"], 20);
  for (auto& w : workers) {
    EXPECT_TRUE(Contains(w->Log(), "waiting")) << w->Log();
    EXPECT_FALSE(Contains(w->Log(), "following learner")) << w->Log();
  }
}

// A worker frozen for a moment makes its peers fall back to its last known position: the run
// finishes but is no longer what the same seed gives in one process, and the learner says so in
// its summary, its metrics and its status.
TEST_F(Integration, FallbackPositionsAreReportedAsLeavingTheReproduciblePath) {
  const std::string cfg = Config("episodes: 48");
  auto learner = Learner(cfg, "ppo");
  auto workers = Workers(cfg);
  ASSERT_TRUE(WaitFor([&] { return MetricsRows() >= 2; }, 60s)) << learner->Log();
  workers[1]->Signal(SIGSTOP);
  std::this_thread::sleep_for(1500ms);  // three peer timeouts of 0.5 s
  workers[1]->Signal(SIGCONT);
  ExpectExit(*learner, 0, 90s, "learner");
  for (auto& w : workers) ExpectExit(*w, 0, 20s, "worker");
  const auto s = Summary();
  EXPECT_FALSE(s["reproducible"].get<bool>()) << s.dump();
  EXPECT_GT(s["fallback_slots"].get<int>(), 0) << s.dump();
  EXPECT_TRUE(Contains(s["not_reproducible_because"].get<std::string>(), "fallback")) << s.dump();
  int senders_with_fallback = 0;
  for (const auto& sender : s["senders"]) senders_with_fallback += sender["fallback_slots"] > 0;
  EXPECT_GE(senders_with_fallback, 1) << s.dump();
  std::ifstream metrics(dir() + "/run/metrics.csv");
  std::string header, line, last;
  std::getline(metrics, header);
  while (std::getline(metrics, line)) last = line;
  auto fields = [](const std::string& csv) {
    std::vector<std::string> out;
    std::stringstream in(csv);
    for (std::string f; std::getline(in, f, ',');) out.push_back(f);
    return out;
  };
  const auto names = fields(header), values = fields(last);
  const auto column = std::find(names.begin(), names.end(), "fallback_slots");
  ASSERT_NE(column, names.end()) << header;
  ASSERT_EQ(values.size(), names.size()) << last;
  EXPECT_NE(values[column - names.begin()], "0") << last;
}

}  // namespace
}  // namespace uavmec
