#include "config/config.h"

#include <gtest/gtest.h>

#include <fstream>

namespace uavmec::config {
namespace {

// Parses `text` and returns the error message, or "" when it loads.
std::string ErrorOf(const std::string& text) {
  try {
    ParseConfig(text, "test.pbtxt");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsAreMODELmd) {
  const RunConfig c = DefaultConfig();
  EXPECT_EQ(c.scenario().num_uavs(), 4);
  EXPECT_EQ(c.scenario().num_sds(), 100);
  EXPECT_DOUBLE_EQ(c.scenario().uav_cpu_hz(), 2e10);
  EXPECT_DOUBLE_EQ(c.physics().blade_power_w(), 79.8563);
  EXPECT_DOUBLE_EQ(c.physics().noise_w(), 1e-13);
  EXPECT_DOUBLE_EQ(c.reward().w_off(), 100);
  EXPECT_DOUBLE_EQ(c.network().learning_rate(), 5e-4);
  EXPECT_DOUBLE_EQ(c.gail().gradient_penalty(), 10);
  const sim::SimParams p = ToSimParams(c);
  EXPECT_EQ(p.observed_uavs, 3);  // -1 resolves to min(3, N - 1)
  EXPECT_EQ(p.ObsDim(), 82);
  EXPECT_NO_THROW(ValidateConfig(c));
}

TEST(Config, PaperScenarioFileLoads) {
  const RunConfig c =
      LoadConfigFile(std::string(UAVMEC_SOURCE_DIR) + "/deploy/configs/paper.pbtxt");
  EXPECT_EQ(ConfigHash(c) == ConfigHash(DefaultConfig()), c.run().name() == "uavmec");
  EXPECT_EQ(c.scenario().slots(), 30);
}

TEST(Config, UnknownFieldIsNamed) {
  const std::string e = ErrorOf("scenario { num_uavz: 4 }");
  EXPECT_NE(e.find("num_uavz"), std::string::npos) << e;
  EXPECT_NE(e.find("test.pbtxt:1"), std::string::npos) << e;
}

TEST(Config, NonPositiveValuesAreNamed) {
  EXPECT_NE(ErrorOf("scenario { slot_s: 0 }").find("scenario.slot_s must be > 0"),
            std::string::npos);
  EXPECT_NE(ErrorOf("scenario { uav_cpu_hz: -2e10 }").find("scenario.uav_cpu_hz"),
            std::string::npos);
  EXPECT_NE(ErrorOf("network { learning_rate: 0 }").find("network.learning_rate"),
            std::string::npos);
  EXPECT_NE(ErrorOf("ppo { gamma: 1.5 }").find("ppo.gamma must lie in [0, 1]"), std::string::npos);
  EXPECT_NE(ErrorOf("physics { noise_w: nan }").find("physics.noise_w"), std::string::npos);
}

TEST(Config, IntrinsicRewardClipMustBeNegativeForEitherForm) {
  EXPECT_NE(ErrorOf("gail { reward_clip: 0 }").find("gail.reward_clip must be < 0"),
            std::string::npos);
  EXPECT_NE(ErrorOf("gail { reward_form: REWARD_NEG_LOG_ONE_MINUS_D reward_clip: 5 }")
                .find("gail.reward_clip"),
            std::string::npos);
}

TEST(Config, SyncLagIsZeroOrOneAndWithinThePolicyLag) {
  EXPECT_NE(ErrorOf("run { sync_lag: 2 }").find("run.sync_lag must be 0 or 1"), std::string::npos);
  EXPECT_NE(ErrorOf("run { sync_lag: 1 } ppo { max_policy_lag: 0 }")
                .find("run.sync_lag must not exceed ppo.max_policy_lag"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("run { sync_lag: 1 }"), "");
}

TEST(Config, IntervalWithMinAboveMaxIsNamed) {
  const std::string e = ErrorOf("scenario { task_bits_min: 6e6 task_bits_max: 5e6 }");
  EXPECT_NE(e.find("scenario.task_bits_min"), std::string::npos) << e;
  EXPECT_NE(e.find("scenario.task_bits_max"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("scenario { deadline_s_min: 6 }").find("deadline_s"), std::string::npos);
  EXPECT_EQ(ErrorOf("scenario { deadline_s_min: 5 deadline_s_max: 5 }"), "");
}

TEST(Config, GridThatDoesNotTileNIsNamed) {
  const std::string e = ErrorOf("scenario { num_uavs: 3 }");
  EXPECT_NE(e.find("does not tile scenario.num_uavs = 3"), std::string::npos) << e;
  EXPECT_EQ(ErrorOf("scenario { num_uavs: 6 grid_rows: 2 grid_cols: 3 }"), "");
}

TEST(Config, MalformedTextAndMissingFile) {
  EXPECT_NE(ErrorOf("scenario { num_uavs: four }"), "");
  EXPECT_NE(ErrorOf("scenario {"), "");
  EXPECT_THROW(LoadConfigFile("/nonexistent/x.pbtxt"), ConfigError);
}

TEST(Config, PrintedConfigIsCompleteAndRoundTrips) {
  const RunConfig c = ParseConfig("scenario { num_sds: 50 }");
  const std::string text = ConfigToText(c);
  for (const char* field : {"num_sds: 50", "blade_power_w: 79.8563", "kappa: 1e-28", "w_u2u: 1",
                            "gradient_penalty: 10", "replicas: 16"}) {
    EXPECT_NE(text.find(field), std::string::npos) << field;
  }
  const RunConfig back = ParseConfig(text);
  EXPECT_EQ(ConfigHash(back), ConfigHash(c));
  EXPECT_NE(ConfigHash(back), ConfigHash(DefaultConfig()));
  EXPECT_NE(ConfigToJson(c).find("\"num_sds\":50"), std::string::npos);
}

TEST(Config, RolloutHashIgnoresLearnerOnlyFields) {
  const RunConfig base = DefaultConfig();
  RunConfig learner = base;
  learner.mutable_run()->set_episodes(123);
  learner.mutable_run()->set_name("other");
  learner.mutable_ppo()->set_epochs(3);
  EXPECT_EQ(RolloutConfigHash(learner), RolloutConfigHash(base));
  RunConfig scenario = base;
  scenario.mutable_scenario()->set_num_sds(50);
  EXPECT_NE(RolloutConfigHash(scenario), RolloutConfigHash(base));
  RunConfig replicas = base;
  replicas.mutable_run()->set_replicas(8);
  EXPECT_NE(RolloutConfigHash(replicas), RolloutConfigHash(base));
}

}  // namespace
}  // namespace uavmec::config
