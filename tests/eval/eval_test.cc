#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "eval/evaluator.h"
#include "eval/plot.h"
#include "eval/report.h"
#include "eval/trace.h"
#include "sim/physics.h"

namespace uavmec::eval {
namespace {

using nlohmann::json;

TEST(Summarize, MeanStdAndStudentTInterval) {
  const Summary s = Summarize({1, 2, 3, 4, 5});
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_NEAR(s.std, std::sqrt(2.5), 1e-12);
  // t_{0.975, 4} = 2.7764451
  EXPECT_NEAR(s.ci_high - s.mean, 2.7764451 * std::sqrt(2.5) / std::sqrt(5.0), 1e-6);
  EXPECT_NEAR(s.mean - s.ci_low, s.ci_high - s.mean, 1e-12);
}

// One value has no spread: its interval is the value itself.
TEST(Summarize, OneValueIsItsOwnInterval) {
  const Summary s = Summarize({2.5});
  EXPECT_EQ(s.mean, 2.5);
  EXPECT_EQ(s.std, 0.0);
  EXPECT_EQ(s.ci_low, 2.5);
  EXPECT_EQ(s.ci_high, 2.5);
}

// uavmec_eval's report of two episodes of two UAVs, by hand: per UAV and in total (the UAVs'
// episode figures summed, the average delay of the sums), each as mean and t-interval
// (t_{0.975, 1} = 12.7062 for two values).
TEST(Report, JsonAndTableCarryEachUavsAndTheTotalFigures) {
  EvalResult r;
  r.num_uavs = 2;
  auto stats = [](int offloads, double delay, double e_move, double e_comp) {
    sim::EpisodeStats s;
    s.offloads = offloads;
    s.delay_total = delay;
    s.e_move = e_move;
    s.e_comp = e_comp;
    return s;
  };
  r.episodes = {{stats(3, 6, 10, 2), stats(1, 1, 4, 1)}, {stats(5, 5, 12, 3), stats(0, 0, 6, 0)}};
  const ReportMeta meta{"expert", "", 9, 0xabcdef, ""};
  const json j = json::parse(ReportJson(r, meta));
  EXPECT_EQ(j["policy"], "expert");
  EXPECT_EQ(j["seed"], 9);
  EXPECT_EQ(j["config_hash"], "0000000000abcdef");
  EXPECT_EQ(j["episodes"], 2);
  const double t = 12.706204736;
  EXPECT_DOUBLE_EQ(j["per_uav"][0]["offloads"]["mean"].get<double>(), 4.0);
  EXPECT_NEAR(j["per_uav"][0]["offloads"]["ci95"][1].get<double>(), 4.0 + t * 1.0, 1e-6);
  EXPECT_DOUBLE_EQ(j["per_uav"][1]["offloads"]["mean"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["per_uav"][1]["E_total"]["mean"].get<double>(), 5.5);    // 5 and 6
  EXPECT_DOUBLE_EQ(j["per_uav"][0]["avg_delay"]["mean"].get<double>(), 1.5);  // 2 and 1
  EXPECT_DOUBLE_EQ(j["total"]["offloads"]["mean"].get<double>(), 4.5);        // 4 and 5
  EXPECT_DOUBLE_EQ(j["total"]["avg_delay"]["mean"].get<double>(), 1.375);     // 7/4 and 5/5
  EXPECT_DOUBLE_EQ(j["total"]["E_move"]["mean"].get<double>(), 16.0);         // 14 and 18
  EXPECT_DOUBLE_EQ(j["total"]["E_comp"]["mean"].get<double>(), 3.0);          // 3 and 3
  EXPECT_DOUBLE_EQ(j["total"]["E_comp"]["std"].get<double>(), 0.0);
  const std::string table = ReportTable(r, meta);
  std::istringstream lines(table);
  std::string first, header, offloads;
  std::getline(lines, first);
  std::getline(lines, header);
  std::getline(lines, offloads);
  EXPECT_EQ(first.rfind("policy expert, 2 episodes, seed 9", 0), 0u) << table;
  std::istringstream h(header), o(offloads);
  std::vector<std::string> htok, otok;
  for (std::string w; h >> w;) htok.push_back(w);
  for (std::string w; o >> w;) otok.push_back(w);
  EXPECT_EQ(htok, (std::vector<std::string>{"metric", "uav", "0", "uav", "1", "total"}));
  EXPECT_EQ(otok, (std::vector<std::string>{"offloads", "4", "+-", "12.7", "0.5", "+-", "6.35",
                                            "4.5", "+-", "6.35"}))
      << table;
}

// A policy trained on contested streams says so, in the table's second line and in the JSON; one
// that was not says nothing of it.
TEST(Report, APolicyTrainedOnContestedStreamsSaysSo) {
  EvalResult r;
  r.num_uavs = 1;
  r.episodes = {{sim::EpisodeStats{}}};
  ReportMeta meta{"ppo v3", "run/latest.ckpt", 1, 1, ""};
  EXPECT_FALSE(json::parse(ReportJson(r, meta)).contains("contested"));
  EXPECT_EQ(ReportTable(r, meta).find("CONTESTED"), std::string::npos);
  meta.contested = "Trajectory group 0 uav 1, RunInfo";
  EXPECT_EQ(json::parse(ReportJson(r, meta))["contested"], "Trajectory group 0 uav 1, RunInfo");
  std::istringstream lines(ReportTable(r, meta));
  std::string first, second;
  std::getline(lines, first);
  std::getline(lines, second);
  EXPECT_EQ(second.rfind("CONTESTED: Trajectory group 0 uav 1, RunInfo had two writers", 0), 0u)
      << second;
}

TEST(Evaluate, ExpertServesMoreThanRandomOnTheSameTasks) {
  const config::RunConfig c = config::DefaultConfig();
  const sim::SimParams p = config::ToSimParams(c);
  EvalOptions o;
  o.episodes = 8;
  const EvalResult expert = Evaluate(c, HeuristicPolicyFactory("expert", p), o);
  const EvalResult random = Evaluate(c, HeuristicPolicyFactory("random", p), o);
  auto total = [](const EvalResult& r, const char* name) {
    double sum = 0;
    for (const auto& ep : r.episodes)
      for (const auto& u : ep) sum += MetricValue(u, name);
    return sum / r.episodes.size();
  };
  EXPECT_GT(total(expert, "offloads"), 1.5 * total(random, "offloads"));
  EXPECT_GT(total(expert, "extrinsic_return"), total(random, "extrinsic_return"));
  EXPECT_LT(total(expert, "violations"), total(random, "violations"));
  EXPECT_THROW(HeuristicPolicyFactory("greedy", p), std::invalid_argument);
}

TEST(Evaluate, ResultsDoNotDependOnReplicas) {
  const config::RunConfig c = config::DefaultConfig();
  const sim::SimParams p = config::ToSimParams(c);
  EvalOptions a, b;
  a.episodes = b.episodes = 5;
  a.replicas = 5;
  b.replicas = 2;
  const EvalResult ra = Evaluate(c, HeuristicPolicyFactory("random", p), a);
  const EvalResult rb = Evaluate(c, HeuristicPolicyFactory("random", p), b);
  ASSERT_EQ(ra.episodes.size(), 5u);
  ASSERT_EQ(rb.episodes.size(), 5u);
  for (int e = 0; e < 5; ++e) {
    for (int u = 0; u < 4; ++u) {
      EXPECT_EQ(ra.episodes[e][u].extrinsic_return, rb.episodes[e][u].extrinsic_return);
    }
  }
}

class TraceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // ctest runs each test as its own process, possibly in parallel: one file per test.
    path_ = ::testing::TempDir() + "/uavmec_trace_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".jsonl";
    config_ = config::ParseConfig("scenario { start: START_UNIFORM }");
    params_ = config::ToSimParams(config_);
    EvalOptions o;
    o.episodes = 2;
    TraceWriter trace(path_);
    result_ = Evaluate(config_, HeuristicPolicyFactory("random", params_), o, &trace);
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::vector<json> Lines() {
    std::ifstream in(path_);
    std::vector<json> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(json::parse(line));
    return lines;
  }
  std::string path_;
  config::RunConfig config_;
  sim::SimParams params_;
  EvalResult result_;
};

TEST_F(TraceTest, LayoutLineCarriesEveryModelParameter) {
  const auto lines = Lines();
  ASSERT_EQ(lines.size(), 1u + 2 * 30 * 4 + 2);
  const json& l = lines[0];
  EXPECT_EQ(l["type"], "layout");
  for (const char* key : {"area",
                          "rows",
                          "cols",
                          "T",
                          "tau",
                          "H",
                          "d_max",
                          "f_max",
                          "P_t",
                          "D_min",
                          "D_max",
                          "C_min",
                          "C_max",
                          "deadline_min",
                          "deadline_max",
                          "R",
                          "S",
                          "P_B",
                          "P_I",
                          "U_tip",
                          "v0",
                          "d0",
                          "rho",
                          "s",
                          "A",
                          "c1",
                          "c2",
                          "f_c",
                          "c",
                          "alpha",
                          "mu_los_db",
                          "mu_nlos_db",
                          "W",
                          "sigma2",
                          "kappa",
                          "lambda",
                          "gamma_ref",
                          "weights",
                          "sds",
                          "uav_start",
                          "config"}) {
    EXPECT_TRUE(l.contains(key)) << key;
  }
  EXPECT_EQ(l["sds"].size(), 100u);
  EXPECT_DOUBLE_EQ(l["P_B"].get<double>(), 79.8563);
  EXPECT_EQ(l["weights"], json({100, 5, 20, 20, 10, 1}));
  EXPECT_EQ(l["config"]["scenario"]["num_sds"], 100);
  // uav_start is episode 0's first pos (random starts here).
  EXPECT_EQ(l["uav_start"][2], lines[1 + 2]["pos"]);
}

TEST_F(TraceTest, StepLinesAreConsistentWithTheModelAndTheEpisodeLines) {
  const auto lines = Lines();
  std::size_t i = 1;
  for (int e = 0; e < 2; ++e) {
    int offloads = 0, violations = 0;
    double e_move = 0, e_comp = 0, f_total = 0, t_total = 0;
    for (int t = 0; t < 30; ++t) {
      for (int u = 0; u < 4; ++u, ++i) {
        const json& s = lines[i];
        ASSERT_EQ(s["type"], "step");
        ASSERT_EQ(s["episode"], e);
        ASSERT_EQ(s["slot"], t);
        ASSERT_EQ(s["uav"], u);
        EXPECT_EQ(s["others_next_pos"].size(), 3u);
        EXPECT_EQ(s["alloc"].size(), 5u);
        // Flight: theta and d from the clipped raw action, then clipping to the sub-area.
        const double u0 = std::clamp(s["a1_raw"][0].get<double>(), -1.0, 1.0);
        const double u1 = std::clamp(s["a1_raw"][1].get<double>(), -1.0, 1.0);
        EXPECT_DOUBLE_EQ(s["theta"].get<double>(), M_PI * (u0 + 1));
        EXPECT_DOUBLE_EQ(s["d_cmd"].get<double>(), 150 * (u1 + 1) / 2);
        const double dx = s["next_pos"][0].get<double>() - s["pos"][0].get<double>();
        const double dy = s["next_pos"][1].get<double>() - s["pos"][1].get<double>();
        EXPECT_NEAR(s["distance"].get<double>(), std::hypot(dx, dy), 1e-9);
        EXPECT_LE(s["distance"].get<double>(), s["d_cmd"].get<double>() + 1e-9);
        EXPECT_NEAR(s["e_move"].get<double>(),
                    5 * sim::PropulsionPower(params_, s["distance"].get<double>() / 5), 1e-9);
        if (t + 1 < 30) {
          EXPECT_EQ(lines[i + 4]["pos"], s["next_pos"]);
        }
        double prev_h = -1, res = 0;
        for (const json& c : s["connected"]) {
          const auto& sd = lines[0]["sds"][c["sd"].get<int>()];
          const double h = std::hypot(sd[0].get<double>() - s["pos"][0].get<double>(),
                                      sd[1].get<double>() - s["pos"][1].get<double>());
          EXPECT_LE(h, 120.0);
          EXPECT_GE(h, prev_h);
          prev_h = h;
          EXPECT_NEAR(c["rate"].get<double>(), sim::UplinkRate(params_, h), 1e-6);
          if (c["served"]) {
            ++offloads;
            EXPECT_GE(c["f"].get<double>(), c["f_min"].get<double>());
            e_comp += c["e_comp"].get<double>();
            t_total += c["delay"].get<double>();
            f_total += 1 - c["b_before"].get<double>() / 30;
            res += c["f"].get<double>();
          } else {
            ++violations;
            EXPECT_TRUE(c["delay"].is_null());
            EXPECT_EQ(c["e_comp"].get<double>(), 0.0);
          }
        }
        EXPECT_NEAR(s["terms"]["res"].get<double>(), res / 2e10, 1e-12);
        e_move += s["e_move"].get<double>();
        const json& w = lines[0]["weights"];
        const json& tm = s["terms"];
        const double r = w[0].get<double>() * tm["off"].get<double>() +
                         w[1].get<double>() * tm["num"].get<double>() +
                         w[2].get<double>() * tm["res"].get<double>() -
                         w[3].get<double>() * tm["move"].get<double>() -
                         w[4].get<double>() * tm["comp"].get<double>() +
                         w[5].get<double>() * tm["u2u"].get<double>();
        EXPECT_NEAR(s["reward"].get<double>(), r, 1e-9);
      }
    }
    const json& ep = lines[i++];
    ASSERT_EQ(ep["type"], "episode");
    EXPECT_EQ(ep["episode"], e);
    EXPECT_EQ(ep["offloads"], offloads);
    EXPECT_EQ(ep["violations"], violations);
    EXPECT_NEAR(ep["E_move"].get<double>(), e_move, 1e-6);
    EXPECT_NEAR(ep["E_comp"].get<double>(), e_comp, 1e-9);
    EXPECT_NEAR(ep["F_total"].get<double>(), f_total, 1e-9);
    EXPECT_NEAR(ep["T_total"].get<double>(), t_total, 1e-9);
    EXPECT_NEAR(ep["E_total"].get<double>(), e_move + e_comp, 1e-6);
  }
}

TEST_F(TraceTest, ReportAndPlotAreWritten) {
  ReportMeta meta;
  meta.policy = "random";
  meta.seed = 2026;
  const json report = json::parse(ReportJson(result_, meta));
  EXPECT_EQ(report["episodes"], 2);
  EXPECT_EQ(report["per_uav"].size(), 4u);
  for (const auto& name : MetricNames()) {
    ASSERT_TRUE(report["total"].contains(name)) << name;
    EXPECT_LE(report["total"][name]["ci95"][0].get<double>(),
              report["total"][name]["mean"].get<double>());
  }
  double sum = 0;
  for (const auto& u : report["per_uav"]) sum += u["offloads"]["mean"].get<double>();
  EXPECT_NEAR(sum, report["total"]["offloads"]["mean"].get<double>(), 1e-9);
  const std::string svg =
      ::testing::TempDir() + "/uavmec_plot_" + std::to_string(getpid()) + ".svg";
  WriteTrajectoryPlot(svg, params_, sim::Layout::Generate(params_), result_, "test");
  std::ifstream in(svg);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n') > 100, true);
  EXPECT_NE(text.find("UAV 3"), std::string::npos);
  EXPECT_NE(text.find("SD offloads, episode 0"), std::string::npos);
  std::remove(svg.c_str());
  EXPECT_THROW(TraceWriter("/nonexistent/dir/trace.jsonl"), std::runtime_error);
}

// The plot draws episode 0's paths, so its SD colours must be episode 0's offloads too.
TEST_F(TraceTest, PlotColoursSdsByTheEpisodeItDraws) {
  ASSERT_EQ(result_.sd_serves_first.size(), result_.sd_serves.size());
  std::vector<double> first(params_.num_sds, 0.0);
  const auto lines = Lines();
  for (const auto& l : lines) {
    if (l["type"] != "step" || l["episode"] != 0) continue;
    for (const auto& c : l["connected"]) {
      if (c["served"]) first[c["sd"].get<int>()] += 1;
    }
  }
  EXPECT_EQ(result_.sd_serves_first, first);
  double all = 0, one = 0;
  for (std::size_t m = 0; m < first.size(); ++m) all += result_.sd_serves[m], one += first[m];
  EXPECT_GT(all, one);  // two episodes were evaluated
  EXPECT_EQ(one, result_.episodes[0][0].offloads + result_.episodes[0][1].offloads +
                     result_.episodes[0][2].offloads + result_.episodes[0][3].offloads);
}

}  // namespace
}  // namespace uavmec::eval
