// The learner's RunDriver fed by the in-process worlds and by DDS (real uavmec_worker processes):
// one suite, both feeds, the same life of a run. A run to its end writes one metrics row per
// update, checkpoints at the cadence and at the end, and a finished summary; a stop writes the
// checkpoint of the last update and a summary that says it did not finish; a resume continues the
// versions, appends to the metrics and ends on the same weights as a straight run, and both feeds
// end on the same weights.
#include "learner/run_driver.h"

#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "config/config.h"
#include "eval/csv.h"
#include "fixture.h"
#include "learner/dds_learner.h"
#include "learner/inprocess.h"
#include "process.h"
#include "rl/checkpoint_io.h"
#include "rl/flop_model.h"

namespace uavmec {
namespace {

using namespace std::chrono_literals;

class RunDriverTest : public Integration, public ::testing::WithParamInterface<std::string> {
 protected:
  bool dds() const { return GetParam() == "dds"; }

  // `checkpoint_every` 0: the file's run.checkpoint_every_updates.
  learner::LearnerOptions Options(const std::string& cfg_path, const std::string& out,
                                  int checkpoint_every = 0) {
    learner::LearnerOptions o;
    o.config = config::LoadConfigFile(cfg_path);
    if (checkpoint_every > 0)
      o.config.mutable_run()->set_checkpoint_every_updates(checkpoint_every);
    o.config.mutable_run()->set_algorithm(config::Run::PPO);
    o.config.mutable_run()->set_name(run_);
    config::ValidateConfig(o.config);
    o.out_dir = out;
    o.quiet = true;
    o.threads = 1;
    o.domain = domain_;
    return o;
  }

  // Runs the driver through the feed under test; over DDS, four workers play for it (started
  // once and kept for the next run of the test, which they join as a new learner).
  int Drive(const learner::LearnerOptions& o, const learner::DriverHooks& hooks,
            const std::string& cfg_path) {
    if (!dds()) return learner::RunInProcess(o, hooks);
    if (workers_.empty()) workers_ = Workers(cfg_path);
    return learner::RunDds(o, hooks);
  }

  int Rows(const std::string& out) const { return MetricsRows(out); }
  std::int64_t CheckpointVersion(const std::string& out) const {
    return rl::ReadCheckpointFile(out + "/latest.ckpt").agents(0).version();
  }

  std::vector<std::unique_ptr<testing::Process>> workers_;
};

// 16 episodes of E = 4: four updates, a checkpoint every two and at the end.
TEST_P(RunDriverTest, ARunToItsEndWritesMetricsCheckpointAndAFinishedSummary) {
  const std::string cfg = Config("episodes: 16");
  const std::string out = dir() + "/run";
  ASSERT_EQ(Drive(Options(cfg, out), {}, cfg), 0);
  EXPECT_EQ(Rows(out), 4);
  EXPECT_EQ(CheckpointVersion(out), 4);
  const auto s = Summary(out);
  EXPECT_TRUE(s["finished"].get<bool>()) << s.dump();
  EXPECT_FALSE(s["stalled"].get<bool>()) << s.dump();
  EXPECT_EQ(s["episodes"], 16);
  EXPECT_EQ(s["version"], 4);
  EXPECT_EQ(s["updates"], 4);
  EXPECT_EQ(s["resumed_version"], -1);
  EXPECT_TRUE(s["reproducible"].get<bool>()) << s.dump();
  EXPECT_EQ(s.contains("senders"), dds()) << "per-sender figures are the DDS feed's own";
  for (auto& w : workers_) ExpectExit(*w, 0, 20s, "worker");
}

// A stop after two updates, then a resume to the end: the same weights as the straight run.
TEST_P(RunDriverTest, AStopCheckpointsAndAResumeEndsOnTheStraightRunsWeights) {
  // No checkpoint at the cadence before the end: the stop's is the only one.
  const std::string cfg = Config("episodes: 16");
  constexpr int kNoCadence = 100;
  const std::string straight = dir() + "/straight", stopped = dir() + "/stopped",
                    resumed = dir() + "/resumed";
  ASSERT_EQ(learner::RunInProcess(Options(cfg, straight, kNoCadence)), 0);

  learner::DriverHooks stop_after_two;
  int polls = 0;
  stop_after_two.stop_requested = [&] {
    // The driver asks before each turn; stop once two rounds are in the metrics file.
    ++polls;
    return Rows(stopped) >= 2;
  };
  ASSERT_EQ(Drive(Options(cfg, stopped, kNoCadence), stop_after_two, cfg), 0);
  EXPECT_GT(polls, 0);
  EXPECT_EQ(Rows(stopped), 2);
  EXPECT_EQ(CheckpointVersion(stopped), 2) << "the stop writes the checkpoint of the last update";
  const auto s = Summary(stopped);
  EXPECT_FALSE(s["finished"].get<bool>()) << s.dump();
  EXPECT_FALSE(s["stalled"].get<bool>()) << s.dump();
  EXPECT_EQ(s["version"], 2);

  learner::LearnerOptions again = Options(cfg, stopped, kNoCadence);
  again.resume_dir = stopped;
  ASSERT_EQ(Drive(again, {}, cfg), 0);
  EXPECT_EQ(Rows(stopped), 4) << "the resumed run appends to the metrics";
  const auto r = Summary(stopped);
  EXPECT_TRUE(r["finished"].get<bool>()) << r.dump();
  EXPECT_EQ(r["resumed_version"], 2);
  EXPECT_EQ(r["version"], 4);
  EXPECT_EQ(WeightsHash(stopped + "/latest.ckpt"), WeightsHash(straight + "/latest.ckpt"));
  for (auto& w : workers_) ExpectExit(*w, 0, 20s, "worker");
}

// learner_summary.json's floor: the FLOP of every round from the epochs each one ran (metrics.csv's
// flight_epochs and alloc_epochs, means over the UAVs, each of the same samples), the updates'
// seconds summed, the training wall time of the last row, and the fractions of them.
TEST_P(RunDriverTest, TheSummarySaysHowCloseTheRunCameToItsFloor) {
  const std::string cfg = Config("episodes: 16");
  const std::string out = dir() + "/floor";
  const learner::LearnerOptions o = Options(cfg, out);
  ASSERT_EQ(Drive(o, {}, cfg), 0);
  const auto f = Summary(out).at("floor");
  const auto rows = eval::ReadCsvColumns(out + "/metrics.csv",
                                         {"flight_epochs", "alloc_epochs", "update_s", "wall_s"});
  const rl::AgentLayout layout = rl::AgentLayout::FromConfig(o.config);
  double flop = 0, update_s = 0;
  for (std::size_t r = 0; r < rows.at("wall_s").size(); ++r) {
    rl::UpdateStats all;
    all.samples = layout.num_uavs * layout.episodes_per_update() * layout.slots;
    all.Set("flight_epochs", rows.at("flight_epochs")[r]);
    all.Set("alloc_epochs", rows.at("alloc_epochs")[r]);
    flop += rl::RoundFlop(o.config, layout, {all});
    update_s += rows.at("update_s")[r];
  }
  EXPECT_EQ(f.at("rounds"), 4);
  EXPECT_EQ(f.at("threads"), 1);
  EXPECT_NEAR(f.at("flop").get<double>(), flop, 1e-9 * flop);
  EXPECT_NEAR(f.at("update_s").get<double>(), update_s, 1e-5);
  EXPECT_NEAR(f.at("train_wall_s").get<double>(), rows.at("wall_s").back(), 1e-3);
  const double floor_s = f.at("flop").get<double>() / (f.at("gemm_gflops").get<double>() * 1e9);
  EXPECT_GT(f.at("gemm_gflops").get<double>(), 0);
  EXPECT_DOUBLE_EQ(f.at("floor_s").get<double>(), floor_s);
  EXPECT_DOUBLE_EQ(f.at("update_fraction").get<double>(), floor_s / f.at("update_s").get<double>());
  EXPECT_DOUBLE_EQ(f.at("wall_fraction").get<double>(),
                   floor_s / f.at("train_wall_s").get<double>());
  ASSERT_GT(f.at("cpu_s").get<double>(), 0);
  EXPECT_DOUBLE_EQ(f.at("cpu_fraction").get<double>(), floor_s / f.at("cpu_s").get<double>());
  for (auto& w : workers_) ExpectExit(*w, 0, 20s, "worker");
}

INSTANTIATE_TEST_SUITE_P(Feeds, RunDriverTest, ::testing::Values("inprocess", "dds"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace uavmec
