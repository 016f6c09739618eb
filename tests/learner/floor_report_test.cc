// The floor a run reports (learner/floor_report.h): FLOP summed over rounds, the updates' time
// summed, the training wall time of the last round, and the fractions of them, by hand.
#include "learner/floor_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "config/config.h"
#include "nn/gemm_rate.h"
#include "rl/flop_model.h"

namespace uavmec::learner {
namespace {

rl::UpdateStats Ppo(int samples, double epochs) {
  rl::UpdateStats s;
  s.samples = samples;
  s.Set("flight_epochs", epochs);
  s.Set("alloc_epochs", epochs);
  return s;
}

// Two PPO rounds at a made-up rate of 0.001 GFLOP/s on 2 threads: the floor is
// flop / 2e6 s; the update fraction divides it by 0.01 + 0.006 s, the wall fraction by the last
// round's wall time, 0.05 s (the first round's 0.02 is a time so far, not a part).
TEST(FloorReport, FractionsOfTheSummedUpdatesAndOfTheLastWallTime) {
  config::RunConfig cfg = config::DefaultConfig();
  cfg.mutable_run()->set_algorithm(config::Run::PPO);
  FloorReport floor(cfg, 2, 0.001);
  EXPECT_TRUE(std::isnan(floor.update_fraction()));
  const std::vector<rl::UpdateStats> round = {Ppo(10, 2), Ppo(10, 3)};
  const double flop = rl::RoundFlop(cfg, rl::AgentLayout::FromConfig(cfg), round);
  floor.AddRound(round, 0.01, 0.02);
  floor.AddRound(round, 0.006, 0.05);
  EXPECT_DOUBLE_EQ(floor.flop(), 2 * flop);
  EXPECT_DOUBLE_EQ(floor.floor_s(), 2 * flop / 2e6);
  EXPECT_DOUBLE_EQ(floor.update_fraction(), 2 * flop / 2e6 / 0.016);
  EXPECT_DOUBLE_EQ(floor.wall_fraction(), 2 * flop / 2e6 / 0.05);

  eval::Json j;
  j.BeginObject();
  floor.AddToSummary(&j);
  j.EndObject();
  const auto s = nlohmann::json::parse(j.str()).at("floor");
  EXPECT_EQ(s.at("rounds"), 2);
  EXPECT_EQ(s.at("threads"), 2);
  EXPECT_DOUBLE_EQ(s.at("flop").get<double>(), 2 * flop);
  EXPECT_DOUBLE_EQ(s.at("wall_fraction").get<double>(), floor.wall_fraction());
  // One core's floor over the process's CPU time since the report was made.
  ASSERT_GT(s.at("cpu_s").get<double>(), 0);
  EXPECT_DOUBLE_EQ(s.at("cpu_fraction").get<double>(),
                   2 * flop / 1e6 / s.at("cpu_s").get<double>());
  EXPECT_EQ(s.at("gemm_measured_at").get<std::string>().size(), 20u);  // 2026-12-24T02:30:00Z
  EXPECT_NE(floor.ProgressText().find("floor"), std::string::npos);
}

// The rate is measured, not assumed.
TEST(GemmRate, MeasuresAPositiveRate) {
  const double rate = nn::MeasureGemmGflops(0.05);
  EXPECT_GT(rate, 0.1);
  EXPECT_LT(rate, 1e5);
}

}  // namespace
}  // namespace uavmec::learner
