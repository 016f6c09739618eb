// metrics.csv: the drops and the fallback slots close every row, under the header's names.
#include "rl/metrics.h"

#include <gtest/gtest.h>
#include <unistd.h>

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

  const std::string path =
      ::testing::TempDir() + "/uavmec_metrics_" + std::to_string(getpid()) + ".csv";
  {
    MetricsWriter writer(path, false, {"value_loss", "kl"});
    writer.Write(m);
  }
  std::ifstream in(path);
  std::string header, row, extra;
  ASSERT_TRUE(std::getline(in, header));
  ASSERT_TRUE(std::getline(in, row));
  EXPECT_FALSE(std::getline(in, extra));
  std::remove(path.c_str());

  const std::string tail = ",value_loss,kl,drops,fallback_slots";
  ASSERT_GE(header.size(), tail.size());
  EXPECT_EQ(header.substr(header.size() - tail.size()), tail) << header;
  const auto names = Fields(header), values = Fields(row);
  ASSERT_EQ(names.size(), 14u + 2 + 2);  // the run's 14 columns, the algorithm's, drops, fallback
  ASSERT_EQ(values.size(), names.size()) << row;
  EXPECT_EQ(values[names.size() - 1], "11");
  EXPECT_EQ(values[names.size() - 2], "3");
}

}  // namespace
}  // namespace uavmec::rl
