// metrics.csv: the drops, the fallback slots and the policy lag close every row, under the
// header's names.
#include "rl/metrics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rl_test_util.h"

namespace uavmec::rl {
namespace {

using testing::Rollout;
using testing::SmallConfig;

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  for (std::string f; std::getline(in, f, ',');) out.push_back(f);
  return out;
}

// metrics.csv of one row `m` under `columns`, read back: the header and the row, and whether
// anything followed them.
struct WrittenCsv {
  std::string header, row;
  bool more = false;
};
WrittenCsv WriteOneRow(const RoundMetrics& m, const std::vector<std::string>& columns,
                       const std::string& name) {
  const std::string path =
      ::testing::TempDir() + "/uavmec_metrics_" + name + "_" + std::to_string(getpid()) + ".csv";
  {
    MetricsWriter writer(path, false, columns);
    writer.Write(m);
  }
  std::ifstream in(path);
  WrittenCsv out;
  std::string extra;
  std::getline(in, out.header);
  std::getline(in, out.row);
  out.more = static_cast<bool>(std::getline(in, extra));
  std::remove(path.c_str());
  return out;
}

TEST(Metrics, RowsEndWithDropsAndTheCoresFallbackSlots) {
  LearnerCore core(WithAlgorithm(SmallConfig(), "ppo"));
  auto batch = Rollout(core, 0);
  batch[1].fallback_slots = 7;
  batch[3].fallback_slots = 4;
  EXPECT_EQ(core.AddTrajectory(batch[1]), "");
  EXPECT_EQ(core.AddTrajectory(batch[3]), "");
  EXPECT_EQ(core.AddTrajectory(batch[3]), "duplicate");
  Trajectory bad = batch[0];
  bad.uav = -1;
  EXPECT_EQ(core.AddTrajectory(bad), "uav");
  Trajectory future = batch[0];
  future.policy_version = 2;
  EXPECT_EQ(core.AddTrajectory(future), "future");
  // Three drops of two causes; 7 + 4 fallback slots, the duplicate's not counted twice.
  const RoundMetrics m = MakeRoundMetrics(core, {}, 1.0, 0);
  EXPECT_EQ(m.drops, 3);
  EXPECT_EQ(m.fallback_slots, 11);

  const WrittenCsv csv = WriteOneRow(m, {"value_loss", "kl"}, "drops");
  const std::string &header = csv.header, &row = csv.row;
  EXPECT_FALSE(csv.more);

  const std::string tail =
      ",value_loss,kl,drops,fallback_slots,policy_lag_mean,policy_lag_max,update_s";
  ASSERT_GE(header.size(), tail.size());
  EXPECT_EQ(header.substr(header.size() - tail.size()), tail) << header;
  const auto names = Fields(header), values = Fields(row);
  // The run's 14 columns, the algorithm's, drops, fallback, the two lags, the update time.
  ASSERT_EQ(names.size(), 14u + 2 + 2 + 2 + 1);
  ASSERT_EQ(values.size(), names.size()) << row;
  EXPECT_EQ(values[names.size() - 4], "11");
  EXPECT_EQ(values[names.size() - 5], "3");
}

// Every run column holds its own figure: a row of distinct values, read back by the header's
// names; E_total is E_move + E_comp.
TEST(Metrics, EachRunColumnHoldsItsFigure) {
  RoundMetrics m;
  m.update = 3;
  m.version = 4;
  m.episodes = 96;
  m.env_steps = 5760;
  m.wall_s = 1.5;
  m.episodes_per_s = 64;
  m.episode_means.assign(kNumEpisodeFields, 0.0);
  m.episode_means[kExtrinsicReturn] = 13000;
  m.episode_means[kOffloads] = 470;
  m.episode_means[kViolations] = 2;
  m.episode_means[kFairnessTotal] = 390;
  m.episode_means[kDelayTotal] = 420;
  m.episode_means[kEnergyMove] = 90000;
  m.episode_means[kEnergyComp] = 3500;
  const WrittenCsv csv = WriteOneRow(m, {}, "columns");
  const auto names = Fields(csv.header), values = Fields(csv.row);
  ASSERT_EQ(values.size(), names.size());
  auto at = [&](const std::string& name) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return std::stod(values[i]);
    }
    ADD_FAILURE() << "no column " << name;
    return std::nan("");
  };
  EXPECT_EQ(at("update"), 3);
  EXPECT_EQ(at("version"), 4);
  EXPECT_EQ(at("episodes"), 96);
  EXPECT_EQ(at("env_steps"), 5760);
  EXPECT_EQ(at("wall_s"), 1.5);
  EXPECT_EQ(at("episodes_per_s"), 64);
  EXPECT_EQ(at("return"), 13000);
  EXPECT_EQ(at("offloads"), 470);
  EXPECT_EQ(at("violations"), 2);
  EXPECT_EQ(at("F_total"), 390);
  EXPECT_EQ(at("T_total"), 420);
  EXPECT_EQ(at("E_move"), 90000);
  EXPECT_EQ(at("E_comp"), 3500);
  EXPECT_EQ(at("E_total"), 93500);
}

// A round's row holds each figure's mean over the agents and the samples of all of them.
TEST(Metrics, RoundFiguresAreMeansOverAgentsAndSamplesTheirSum) {
  UpdateStats a, b, c;
  a.Set("value_loss", 1.0);
  b.Set("value_loss", 2.0);
  c.Set("value_loss", 6.0);
  a.Set("kl", 0.03);
  b.Set("kl", 0.0);
  c.Set("kl", 0.0);
  a.samples = 100;
  b.samples = 20;
  c.samples = 3;
  const UpdateStats m = AverageStats({a, b, c});
  EXPECT_DOUBLE_EQ(m.Get("value_loss"), 3.0);
  EXPECT_DOUBLE_EQ(m.Get("kl"), 0.01);
  EXPECT_EQ(m.samples, 123);
}

// A resumed run appends to its metrics.csv; a file that exists but is empty (the crash came
// before the first row was flushed) still gets its header, and a file with rows does not get
// a second one.
TEST(Metrics, AppendingWritesTheHeaderOnlyToAnEmptyFile) {
  const std::string path =
      ::testing::TempDir() + "/uavmec_metrics_append_" + std::to_string(getpid()) + ".csv";
  std::fclose(std::fopen(path.c_str(), "w"));
  RoundMetrics m;
  m.episode_means.assign(kNumEpisodeFields, 0.0);
  m.update = 1;
  { MetricsWriter(path, true, {}).Write(m); }
  m.update = 2;
  { MetricsWriter(path, true, {}).Write(m); }
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::remove(path.c_str());
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].rfind("update,version,episodes,", 0), 0u) << lines[0];
  EXPECT_EQ(Fields(lines[1])[0], "1");
  EXPECT_EQ(Fields(lines[2])[0], "2");
}

// Async: two UAVs played batch 1 with version 0 while the learner was at 1 (lag 1), two with
// version 1 (lag 0): mean 0.5, max 1, in the round's metrics and its row.
TEST(Metrics, PolicyLagIsTheVersionGapOfWhatTheRoundConsumed) {
  LearnerCore core(WithAlgorithm(SmallConfig("run { sync: false }"), "ppo"));
  for (auto& t : Rollout(core, 0)) ASSERT_EQ(core.AddTrajectory(std::move(t)), "");
  ASSERT_FALSE(core.UpdateReady().empty());
  EXPECT_EQ(core.last_policy_lag_mean(), 0.0);
  EXPECT_EQ(core.last_policy_lag_max(), 0);
  auto batch = Rollout(core, 1);
  ASSERT_EQ(batch.size(), 4u);
  batch[0].policy_version = 0;
  batch[2].policy_version = 0;
  for (auto& t : batch) ASSERT_EQ(core.AddTrajectory(std::move(t)), "");
  ASSERT_EQ(core.UpdateReady().size(), 4u);
  EXPECT_DOUBLE_EQ(core.last_policy_lag_mean(), 0.5);
  EXPECT_EQ(core.last_policy_lag_max(), 1);
  // A PPO update of four agents does real work: its time is measured, not left at 0.
  EXPECT_GT(core.last_update_s(), 0.0);
  const RoundMetrics m = MakeRoundMetrics(core, {}, 1.0, 0);
  EXPECT_DOUBLE_EQ(m.policy_lag_mean, 0.5);
  EXPECT_EQ(m.policy_lag_max, 1);
  EXPECT_EQ(m.update_s, core.last_update_s());
  const auto values = Fields(WriteOneRow(m, {}, "lag").row);
  ASSERT_GE(values.size(), 3u);
  EXPECT_EQ(values[values.size() - 3], "0.5");
  EXPECT_EQ(values[values.size() - 2], "1");
  EXPECT_DOUBLE_EQ(std::stod(values[values.size() - 1]), std::round(m.update_s * 1e6) / 1e6);
}

// The terminal's progress line: each figure of the round in its place, the policy figures of
// the method's family (PPO's value loss, KLs and entropies; DDPG's Q loss, Q and steps) and
// DPPOIL's discriminator accuracy and alpha.
TEST(ProgressLine, EachFigureOfTheRoundInItsPlace) {
  RoundMetrics m;
  m.episodes = 120;
  m.episodes_per_s = 12.34;
  m.version = 7;
  m.episode_means.assign(kNumEpisodeFields, 0.0);
  m.episode_means[kExtrinsicReturn] = -5.25;
  m.episode_means[kOffloads] = 42.5;
  m.episode_means[kViolations] = 3.0;
  m.policy_lag_mean = 0.5;
  m.policy_lag_max = 1;
  m.drops = 2;
  UpdateStats ppo;
  ppo.Set("value_loss", 0.125);
  ppo.Set("approx_kl_flight", 0.01);
  ppo.Set("approx_kl_alloc", 0.002);
  ppo.Set("entropy_flight", 1.5);
  ppo.Set("entropy_alloc", -2.25);
  m.mean_stats = ppo;
  EXPECT_EQ(ProgressLine(m, 400),
            "episodes 120/400  12.3 ep/s  v7  return -5.2  offloads 42.5  viol 3.0  vloss 0.125  "
            "kl 0.01/0.002  ent 1.50/-2.25  lag 0.50/1  drops 2");
  UpdateStats dppoil = ppo;
  dppoil.Set("disc_accuracy", 0.75);
  dppoil.Set("alpha", 0.5);
  m.mean_stats = dppoil;
  EXPECT_EQ(ProgressLine(m, 400),
            "episodes 120/400  12.3 ep/s  v7  return -5.2  offloads 42.5  viol 3.0  vloss 0.125  "
            "kl 0.01/0.002  ent 1.50/-2.25  D-acc 0.75  alpha 0.50  lag 0.50/1  drops 2");
  UpdateStats ddpg;
  ddpg.Set("critic_loss", 2.5);
  ddpg.Set("actor_q", -1.75);
  ddpg.Set("gradient_steps", 48);
  m.mean_stats = ddpg;
  EXPECT_EQ(ProgressLine(m, 400),
            "episodes 120/400  12.3 ep/s  v7  return -5.2  offloads 42.5  viol 3.0  qloss 2.5  "
            "Q -1.75  steps 48  lag 0.50/1  drops 2");
}

// UpdateStats keeps one value a name: setting it again replaces it; an unmeasured name is refused
// naming it.
TEST(UpdateStatsFigures, SetReplacesAndGetRefusesAnUnknownName) {
  UpdateStats s;
  s.Set("value_loss", 1.0);
  s.Set("value_loss", 2.0);
  EXPECT_EQ(s.values().size(), 1u);
  EXPECT_EQ(s.Get("value_loss"), 2.0);
  EXPECT_FALSE(s.Has("alpha"));
  try {
    s.Get("alpha");
    ADD_FAILURE() << "no throw";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("'alpha'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace uavmec::rl
