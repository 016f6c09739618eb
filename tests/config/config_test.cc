#include "config/config.h"

#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <string>
#include <utility>
#include <vector>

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
  // Each learner-only section and run field on its own: a worker's config file need not repeat
  // any of them.
  const std::vector<std::pair<const char*, std::function<void(RunConfig*)>>> learner_only = {
      {"ppo", [](RunConfig* c) { c->mutable_ppo()->set_clip_epsilon(0.3); }},
      {"gail", [](RunConfig* c) { c->mutable_gail()->set_alpha(3); }},
      {"mappo", [](RunConfig* c) { c->mutable_mappo()->set_critic_hidden(16); }},
      {"ddpg", [](RunConfig* c) { c->mutable_ddpg()->set_tau(0.5); }},
      {"run.algorithm", [](RunConfig* c) { c->mutable_run()->set_algorithm(config::Run::MADDPG); }},
      {"run.checkpoint_every_updates",
       [](RunConfig* c) { c->mutable_run()->set_checkpoint_every_updates(7); }},
      {"run.stall_timeout_s", [](RunConfig* c) { c->mutable_run()->set_stall_timeout_s(9); }},
  };
  for (const auto& [what, change] : learner_only) {
    RunConfig other = base;
    change(&other);
    EXPECT_NE(ConfigHash(other), ConfigHash(base)) << what;
    EXPECT_EQ(RolloutConfigHash(other), RolloutConfigHash(base)) << what;
  }
  RunConfig scenario = base;
  scenario.mutable_scenario()->set_num_sds(50);
  EXPECT_NE(RolloutConfigHash(scenario), RolloutConfigHash(base));
  RunConfig replicas = base;
  replicas.mutable_run()->set_replicas(8);
  EXPECT_NE(RolloutConfigHash(replicas), RolloutConfigHash(base));
}

// "section { field: value }" for a dotted path "section.field".
std::string SetText(const std::string& path, const std::string& value) {
  const std::size_t dot = path.find('.');
  return path.substr(0, dot) + " { " + path.substr(dot + 1) + ": " + value + " }";
}

bool Names(const std::string& error, const std::string& what) {
  return error.find(what) != std::string::npos;
}

enum class Rule { kPositive, kNonNegative, kUnitInterval };

// Every constrained field of the model and the learner, by hand from docs/model.md's meaning of
// each parameter (a count, a length, a power, a rate is positive; a weight or a coefficient that
// may switch a term off is non-negative; a discount or a fraction lies in [0, 1]).
struct Constrained {
  const char* path;
  Rule rule;
};
const Constrained kConstrained[] = {
    {"scenario.area_m", Rule::kPositive},
    {"scenario.grid_rows", Rule::kPositive},
    {"scenario.grid_cols", Rule::kPositive},
    {"scenario.num_uavs", Rule::kPositive},
    {"scenario.num_sds", Rule::kPositive},
    {"scenario.slots", Rule::kPositive},
    {"scenario.slot_s", Rule::kPositive},
    {"scenario.altitude_m", Rule::kPositive},
    {"scenario.uav_mass_kg", Rule::kPositive},
    {"scenario.max_flight_m", Rule::kPositive},
    {"scenario.uav_cpu_hz", Rule::kPositive},
    {"scenario.sd_tx_power_w", Rule::kPositive},
    {"scenario.task_bits_min", Rule::kPositive},
    {"scenario.task_bits_max", Rule::kPositive},
    {"scenario.cycles_per_bit_min", Rule::kPositive},
    {"scenario.cycles_per_bit_max", Rule::kPositive},
    {"scenario.deadline_s_min", Rule::kPositive},
    {"scenario.deadline_s_max", Rule::kPositive},
    {"scenario.coverage_radius_m", Rule::kPositive},
    {"scenario.max_served", Rule::kPositive},
    {"scenario.observed_sds", Rule::kPositive},
    {"physics.blade_power_w", Rule::kPositive},
    {"physics.induced_power_w", Rule::kPositive},
    {"physics.tip_speed_mps", Rule::kPositive},
    {"physics.hover_induced_velocity_mps", Rule::kPositive},
    {"physics.fuselage_drag_ratio", Rule::kNonNegative},
    {"physics.air_density", Rule::kPositive},
    {"physics.rotor_solidity", Rule::kPositive},
    {"physics.rotor_disc_area_m2", Rule::kPositive},
    {"physics.los_c1", Rule::kPositive},
    {"physics.los_c2", Rule::kPositive},
    {"physics.carrier_hz", Rule::kPositive},
    {"physics.light_speed_mps", Rule::kPositive},
    {"physics.path_loss_exponent", Rule::kPositive},
    {"physics.bandwidth_hz", Rule::kPositive},
    {"physics.noise_w", Rule::kPositive},
    {"physics.kappa", Rule::kPositive},
    {"reward.fairness_lambda", Rule::kNonNegative},
    {"reward.gamma_ref", Rule::kPositive},
    {"network.hidden", Rule::kPositive},
    {"network.layers", Rule::kPositive},
    {"network.learning_rate", Rule::kPositive},
    {"network.adam_epsilon", Rule::kPositive},
    {"network.max_grad_norm", Rule::kPositive},
    {"ppo.gamma", Rule::kUnitInterval},
    {"ppo.gae_lambda", Rule::kUnitInterval},
    {"ppo.epochs", Rule::kPositive},
    {"ppo.minibatches", Rule::kPositive},
    {"ppo.clip_epsilon", Rule::kPositive},
    {"ppo.value_coef", Rule::kNonNegative},
    {"ppo.entropy_coef_flight", Rule::kNonNegative},
    {"ppo.entropy_coef_alloc", Rule::kNonNegative},
    {"ppo.max_policy_lag", Rule::kNonNegative},
    {"ppo.target_kl", Rule::kNonNegative},
    {"gail.alpha", Rule::kNonNegative},
    {"gail.alpha_decay_fraction", Rule::kUnitInterval},
    {"gail.gradient_penalty", Rule::kNonNegative},
    {"gail.skip_accuracy", Rule::kUnitInterval},
    {"gail.epochs", Rule::kPositive},
    {"gail.expert_buffer_episodes", Rule::kPositive},
    {"run.episodes", Rule::kPositive},
    {"run.replicas", Rule::kPositive},
    {"run.checkpoint_every_updates", Rule::kPositive},
    {"run.groups", Rule::kPositive},
    {"run.peer_timeout_s", Rule::kPositive},
    {"run.sync_lag", Rule::kNonNegative},
    {"mappo.critic_hidden", Rule::kPositive},
};

bool IsMaxOfInterval(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, "_max") == 0;
}

TEST(ConfigValidation, EveryConstrainedFieldRejectsItsViolationsByName) {
  for (const Constrained& c : kConstrained) {
    SCOPED_TRACE(c.path);
    const std::string path = c.path;
    std::vector<std::string> bad, good;
    std::string rule;
    switch (c.rule) {
      case Rule::kPositive:
        bad = {"0", "-1"};
        rule = "must be > 0";
        break;
      case Rule::kNonNegative:
        bad = {"-1"};
        good = {"0"};
        rule = "must be >= 0";
        break;
      case Rule::kUnitInterval:
        bad = {"-0.1", "1.1"};
        good = {"0", "1"};
        rule = "must lie in [0, 1]";
        break;
    }
    for (const std::string& v : bad) {
      const std::string e = ErrorOf(SetText(path, v));
      // X_max <= 0 already breaks X_min <= X_max, which is checked first and names both.
      const std::string want = IsMaxOfInterval(path) ? path : path + " " + rule;
      EXPECT_TRUE(Names(e, want)) << v << ": " << e;
    }
    for (const std::string& v : good) EXPECT_EQ(ErrorOf(SetText(path, v)), "") << v;
  }
  // Tiny positive values pass the positive rule.
  EXPECT_EQ(ErrorOf("physics { kappa: 1e-300 }"), "");
  EXPECT_EQ(ErrorOf("scenario { slot_s: 1e-9 }"), "");
}

// Every numeric field of the model's sections (docs/model.md sections 1, 2, 3, 6) is either in
// the table above or one that may take any finite value (q, a seed, a fading mean, a weight), so
// a constraint dropped from, or added to, the model's schema fails here. The learner's sections
// grow with each algorithm; for them the walk below checks that whatever they declare is enforced.
TEST(ConfigValidation, ModelFieldsAreConstrainedExactlyAsTheTableSays) {
  using google::protobuf::FieldDescriptor;
  const std::set<std::string> unconstrained = {
      "scenario.observed_uavs", "scenario.layout_seed", "physics.mu_los_db", "physics.mu_nlos_db",
      "reward.w_off",           "reward.w_num",         "reward.w_res",      "reward.w_move",
      "reward.w_comp",          "reward.w_u2u"};
  std::set<std::string> table;
  for (const Constrained& c : kConstrained) table.insert(c.path);
  const auto* root = RunConfig::descriptor();
  std::set<std::string> seen;
  for (int s = 0; s < root->field_count(); ++s) {
    const FieldDescriptor* section = root->field(s);
    if (section->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) continue;
    const auto* d = section->message_type();
    for (int i = 0; i < d->field_count(); ++i) {
      const FieldDescriptor* f = d->field(i);
      const std::string path = section->name() + "." + f->name();
      seen.insert(path);
      if (section->name() != "scenario" && section->name() != "physics" &&
          section->name() != "reward") {
        continue;
      }
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_ENUM:
        case FieldDescriptor::CPPTYPE_BOOL:
        case FieldDescriptor::CPPTYPE_STRING:
        case FieldDescriptor::CPPTYPE_MESSAGE:
          continue;
        default:
          break;
      }
      EXPECT_EQ(table.count(path) + unconstrained.count(path), 1u) << path;
      if (unconstrained.count(path)) {
        // Negative where the type allows it (q = -3 is the cross-field rule's, tested below).
        const bool unsigned_or_q =
            f->cpp_type() == FieldDescriptor::CPPTYPE_UINT64 || path == "scenario.observed_uavs";
        EXPECT_EQ(ErrorOf(SetText(path, unsigned_or_q ? "7" : "-3")), "") << path;
      }
    }
  }
  for (const std::string& path : table) EXPECT_TRUE(seen.count(path)) << path << " not in schema";
}

// Whatever the table holds, every option declared in the schema (including fields added after
// this test) is enforced, and every floating field of every section rejects NaN and +-Inf by name.
TEST(ConfigValidation, EveryDeclaredOptionAndEveryFloatingFieldIsEnforced) {
  using google::protobuf::FieldDescriptor;
  const auto* root = RunConfig::descriptor();
  int checked = 0, floating = 0;
  for (int s = 0; s < root->field_count(); ++s) {
    const FieldDescriptor* section = root->field(s);
    if (section->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) continue;
    const auto* d = section->message_type();
    for (int i = 0; i < d->field_count(); ++i) {
      const FieldDescriptor* f = d->field(i);
      const std::string path = section->name() + "." + f->name();
      SCOPED_TRACE(path);
      const auto& o = f->options();
      const std::string who = IsMaxOfInterval(path) ? path : path + " must";
      if (o.GetExtension(positive)) {
        EXPECT_TRUE(Names(ErrorOf(SetText(path, "0")), who));
        ++checked;
      }
      if (o.GetExtension(non_negative)) {
        EXPECT_TRUE(
            Names(ErrorOf(SetText(path, "-1")), who + (IsMaxOfInterval(path) ? "" : " be >= 0")));
        ++checked;
      }
      if (o.GetExtension(unit_interval)) {
        EXPECT_TRUE(Names(ErrorOf(SetText(path, "1.5")), path + " must lie in [0, 1]"));
        EXPECT_TRUE(Names(ErrorOf(SetText(path, "-0.5")), path + " must lie in [0, 1]"));
        ++checked;
      }
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE ||
          f->cpp_type() == FieldDescriptor::CPPTYPE_FLOAT) {
        ++floating;
        for (const char* v : {"nan", "inf", "-inf"}) {
          // X_max = -inf already breaks X_min <= X_max, which is checked first and names both.
          const bool interval = IsMaxOfInterval(path) && std::string(v) == "-inf";
          EXPECT_TRUE(Names(ErrorOf(SetText(path, v)), interval ? path : path + " must be finite"))
              << v;
        }
      }
    }
  }
  EXPECT_GE(checked, static_cast<int>(std::size(kConstrained)));
  EXPECT_GT(floating, 50);
}

TEST(ConfigValidation, UnknownFieldsAndValuesAreNamedWithTheirLine) {
  const auto* root = RunConfig::descriptor();
  for (int s = 0; s < root->field_count(); ++s) {
    if (root->field(s)->message_type() == nullptr) continue;
    const std::string section = root->field(s)->name();
    const std::string e = ErrorOf("\n" + section + " {\n  no_such_field: 1\n}\n");
    EXPECT_TRUE(Names(e, "no_such_field")) << e;
    EXPECT_TRUE(Names(e, "test.pbtxt:3")) << e;
  }
  EXPECT_TRUE(Names(ErrorOf("no_such_section { }"), "no_such_section"));
  EXPECT_TRUE(Names(ErrorOf("scenario { start: START_NOWHERE }"), "START_NOWHERE"));
  EXPECT_TRUE(Names(ErrorOf("gail { reward_form: REWARD_D }"), "REWARD_D"));
  EXPECT_TRUE(Names(ErrorOf("scenario {\n num_uavs: 2.5 }"), "test.pbtxt:2:"));
}

TEST(ConfigValidation, EveryIntervalNeedsMinAtMostMax) {
  struct Interval {
    const char* base;
    const char* max;
    const char* above;  // just above max
  };
  const Interval intervals[] = {{"task_bits", "5e6", "5000001"},
                                {"cycles_per_bit", "1500", "1500.5"},
                                {"deadline_s", "5", "5.0001"}};
  for (const Interval& i : intervals) {
    SCOPED_TRACE(i.base);
    const std::string base = i.base;
    const std::string e =
        ErrorOf("scenario { " + base + "_min: " + i.above + " " + base + "_max: " + i.max + " }");
    EXPECT_TRUE(Names(e, "interval scenario." + base)) << e;
    EXPECT_TRUE(Names(e, "scenario." + base + "_min")) << e;
    EXPECT_TRUE(Names(e, "scenario." + base + "_max")) << e;
    // Lowering max below the default min is caught the same way.
    EXPECT_TRUE(Names(ErrorOf("scenario { " + base + "_max: 0.5 }"), "interval scenario." + base));
    // A degenerate interval is allowed.
    EXPECT_EQ(ErrorOf("scenario { " + base + "_min: " + i.max + " }"), "");
  }
}

TEST(ConfigValidation, GridMustTileTheUavs) {
  struct Grid {
    int rows, cols, uavs;
    bool ok;
  };
  const Grid grids[] = {{1, 1, 1, true},  {1, 4, 4, true},  {4, 1, 4, true},  {2, 2, 4, true},
                        {2, 3, 6, true},  {3, 1, 3, true},  {1, 3, 4, false}, {2, 3, 4, false},
                        {2, 2, 3, false}, {2, 2, 5, false}, {3, 3, 6, false}, {1, 2, 1, false}};
  for (const Grid& g : grids) {
    const std::string text = "scenario { grid_rows: " + std::to_string(g.rows) +
                             " grid_cols: " + std::to_string(g.cols) +
                             " num_uavs: " + std::to_string(g.uavs) + " }";
    SCOPED_TRACE(text);
    const std::string e = ErrorOf(text);
    if (g.ok) {
      EXPECT_EQ(e, "");
    } else {
      EXPECT_TRUE(Names(e, "scenario.grid_rows x scenario.grid_cols")) << e;
      EXPECT_TRUE(Names(e, "does not tile scenario.num_uavs = " + std::to_string(g.uavs))) << e;
    }
  }
}

TEST(ConfigValidation, CrossFieldRules) {
  // q = -1 means min(3, N - 1); below that is an error.
  EXPECT_TRUE(Names(ErrorOf("scenario { observed_uavs: -2 }"), "scenario.observed_uavs"));
  EXPECT_EQ(ErrorOf("scenario { observed_uavs: 0 }"), "");
  // Minibatches of at least one step: at most E x T of them (2 x 30 = 60).
  EXPECT_TRUE(Names(ErrorOf("run { replicas: 2 } ppo { minibatches: 61 }"), "ppo.minibatches"));
  EXPECT_EQ(ErrorOf("run { replicas: 2 } ppo { minibatches: 60 }"), "");
  EXPECT_TRUE(Names(ErrorOf("run { replicas: 2 } scenario { slots: 3 } ppo { minibatches: 7 }"),
                    "ppo.minibatches"));
  EXPECT_EQ(ErrorOf("run { replicas: 2 } scenario { slots: 3 } ppo { minibatches: 6 }"), "");
  EXPECT_EQ(ErrorOf("gail { reward_clip: -0.001 }"), "");
  EXPECT_EQ(ErrorOf("run { sync_lag: 1 } ppo { max_policy_lag: 1 }"), "");
}

// The status topics name missing senders in a sequence bounded by 64 groups (the IDL's kMaxGroups):
// 64 groups load, 65 are refused by name.
TEST(ConfigValidation, AtMost64Groups) {
  EXPECT_EQ(ErrorOf("run { groups: 64 }"), "");
  EXPECT_TRUE(Names(ErrorOf("run { groups: 65 }"), "run.groups"));
}

TEST(Config, ToSimParamsCarriesEveryModelField) {
  // Every model field set to a value of its own, so a field read into the wrong member shows.
  const RunConfig c = ParseConfig(R"(
    scenario {
      area_m: 900 grid_rows: 1 grid_cols: 3 num_uavs: 3 num_sds: 77 slots: 31 slot_s: 4.5
      altitude_m: 110 max_flight_m: 140 uav_cpu_hz: 1.5e10 sd_tx_power_w: 0.2
      task_bits_min: 2e6 task_bits_max: 6e6 cycles_per_bit_min: 600 cycles_per_bit_max: 1600
      deadline_s_min: 1.5 deadline_s_max: 4.5 coverage_radius_m: 130 max_served: 3
      observed_sds: 9 observed_uavs: 1 start: START_UNIFORM layout_seed: 99 free_flight: true
    }
    physics {
      blade_power_w: 81 induced_power_w: 89 tip_speed_mps: 121 hover_induced_velocity_mps: 4.1
      fuselage_drag_ratio: 0.61 air_density: 1.226 rotor_solidity: 0.051 rotor_disc_area_m2: 0.504
      los_c1: 9.62 los_c2: 0.161 carrier_hz: 2.1e9 light_speed_mps: 2.99e8
      path_loss_exponent: 2.7 mu_los_db: 1.1 mu_nlos_db: 21 bandwidth_hz: 1.1e6 noise_w: 2e-13
      kappa: 3e-28
    }
    reward {
      fairness_lambda: 0.7 gamma_ref: 11 w_off: 101 w_num: 6 w_res: 21 w_move: 22 w_comp: 12
      w_u2u: 2
    }
  )");
  const sim::SimParams p = ToSimParams(c);
  struct Field {
    const char* name;
    double got, want;
  };
  const Field fields[] = {
      {"area_m", p.area_m, 900},
      {"grid_rows", double(p.grid_rows), 1},
      {"grid_cols", double(p.grid_cols), 3},
      {"num_uavs", double(p.num_uavs), 3},
      {"num_sds", double(p.num_sds), 77},
      {"slots", double(p.slots), 31},
      {"slot_s", p.slot_s, 4.5},
      {"altitude_m", p.altitude_m, 110},
      {"max_flight_m", p.max_flight_m, 140},
      {"uav_cpu_hz", p.uav_cpu_hz, 1.5e10},
      {"sd_tx_power_w", p.sd_tx_power_w, 0.2},
      {"task_bits_min", p.task_bits_min, 2e6},
      {"task_bits_max", p.task_bits_max, 6e6},
      {"cycles_per_bit_min", p.cycles_per_bit_min, 600},
      {"cycles_per_bit_max", p.cycles_per_bit_max, 1600},
      {"deadline_s_min", p.deadline_s_min, 1.5},
      {"deadline_s_max", p.deadline_s_max, 4.5},
      {"coverage_radius_m", p.coverage_radius_m, 130},
      {"max_served", double(p.max_served), 3},
      {"observed_sds", double(p.observed_sds), 9},
      {"observed_uavs", double(p.observed_uavs), 1},
      {"start", p.start == sim::StartPosition::kUniform ? 1.0 : 0.0, 1},
      {"layout_seed", double(p.layout_seed), 99},
      {"free_flight", p.free_flight ? 1.0 : 0.0, 1},
      {"blade_power_w", p.blade_power_w, 81},
      {"induced_power_w", p.induced_power_w, 89},
      {"tip_speed_mps", p.tip_speed_mps, 121},
      {"hover_induced_velocity_mps", p.hover_induced_velocity_mps, 4.1},
      {"fuselage_drag_ratio", p.fuselage_drag_ratio, 0.61},
      {"air_density", p.air_density, 1.226},
      {"rotor_solidity", p.rotor_solidity, 0.051},
      {"rotor_disc_area_m2", p.rotor_disc_area_m2, 0.504},
      {"los_c1", p.los_c1, 9.62},
      {"los_c2", p.los_c2, 0.161},
      {"carrier_hz", p.carrier_hz, 2.1e9},
      {"light_speed_mps", p.light_speed_mps, 2.99e8},
      {"path_loss_exponent", p.path_loss_exponent, 2.7},
      {"mu_los_db", p.mu_los_db, 1.1},
      {"mu_nlos_db", p.mu_nlos_db, 21},
      {"bandwidth_hz", p.bandwidth_hz, 1.1e6},
      {"noise_w", p.noise_w, 2e-13},
      {"kappa", p.kappa, 3e-28},
      {"fairness_lambda", p.fairness_lambda, 0.7},
      {"gamma_ref", p.gamma_ref, 11},
      {"w_off", p.weights[0], 101},
      {"w_num", p.weights[1], 6},
      {"w_res", p.weights[2], 21},
      {"w_move", p.weights[3], 22},
      {"w_comp", p.weights[4], 12},
      {"w_u2u", p.weights[5], 2},
  };
  for (const Field& f : fields) EXPECT_EQ(f.got, f.want) << f.name;
  EXPECT_EQ(p.start, sim::StartPosition::kUniform);
  EXPECT_EQ(ToSimParams(DefaultConfig()).start, sim::StartPosition::kCentre);
}

TEST(Config, ObservedUavsMinusOneResolvesToMinOf3AndNMinus1) {
  struct Case {
    const char* grid;
    int q;
  };
  const Case cases[] = {{"grid_rows: 1 grid_cols: 1 num_uavs: 1", 0},
                        {"grid_rows: 1 grid_cols: 2 num_uavs: 2", 1},
                        {"grid_rows: 1 grid_cols: 3 num_uavs: 3", 2},
                        {"grid_rows: 2 grid_cols: 2 num_uavs: 4", 3},
                        {"grid_rows: 2 grid_cols: 3 num_uavs: 6", 3}};
  for (const Case& c : cases) {
    const sim::SimParams p = ToSimParams(ParseConfig(std::string("scenario { ") + c.grid + " }"));
    EXPECT_EQ(p.observed_uavs, c.q) << c.grid;
    EXPECT_EQ(p.ObsDim(), 3 + 7 * 10 + 3 * c.q) << c.grid;
  }
}

// An explicit q is kept as it is, 0 too (no other UAV observed): only -1 means min(3, N - 1).
TEST(Config, AnExplicitObservedUavsIsKeptAsItIsZeroToo) {
  for (const int q : {0, 1, 3}) {
    const sim::SimParams p =
        ToSimParams(ParseConfig("scenario { observed_uavs: " + std::to_string(q) + " }"));
    EXPECT_EQ(p.observed_uavs, q);
    EXPECT_EQ(p.ObsDim(), 3 + 7 * 10 + 3 * q) << q;
  }
}

}  // namespace
}  // namespace uavmec::config

namespace uavmec::config {
namespace {

// The named diff a worker or the expert prints when its config will not do for the learner's.
TEST(ConfigComparison, TheFirstDifferingFieldIsNamedWithBothValues) {
  const RunConfig base = DefaultConfig();
  RunConfig mine = base;
  mine.mutable_scenario()->set_num_sds(50);
  mine.mutable_reward()->set_w_off(0.25);  // later in declaration order: not the one named
  EXPECT_EQ(ConfigDifference(mine, base), "scenario.num_sds is 50 here, 100 at the learner");
  EXPECT_EQ(ConfigDifference(base, base), "");
  RunConfig weights = base;
  weights.mutable_network()->set_hidden(32);
  EXPECT_EQ(
      ConfigDifference(weights, base),
      "network.hidden is 32 here, " + std::to_string(base.network().hidden()) + " at the learner");
}

TEST(ConfigComparison, RolloutMismatchIsEmptyForTheLearnersHashAndNamesTheFieldOtherwise) {
  const RunConfig learners = DefaultConfig();
  RunConfig mine = learners;
  mine.mutable_ppo()->set_epochs(3);  // learner-only: no mismatch
  EXPECT_EQ(RolloutMismatch(mine, RolloutConfigHash(learners), &learners), "");
  mine.mutable_scenario()->set_slots(20);
  EXPECT_EQ(RolloutMismatch(mine, RolloutConfigHash(learners), &learners),
            "scenario.slots is 20 here, " + std::to_string(learners.scenario().slots()) +
                " at the learner");
  // A hash its own text does not give: no learner computed it.
  EXPECT_EQ(RolloutMismatch(learners, RolloutConfigHash(learners) ^ 1, &learners),
            "the RunInfo's config hash does not match its own config text (a forged or corrupted "
            "RunInfo)");
  EXPECT_EQ(RolloutMismatch(mine, RolloutConfigHash(learners), nullptr, "line 3: junk"),
            "the learner's config text does not parse here (line 3: junk)");
}

}  // namespace
}  // namespace uavmec::config
