// uavmec_compare's steps (tools/compare.h) on inputs small enough to work out by hand: a trace's
// figures, a cell without rows refused, and the aggregation of in-memory cells into curves,
// figures, the cell Fig. 3(c) shows and the methods not run. deploy/reproduce.sh's test covers
// the files written end to end.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "config/config.h"
#include "eval/report.h"
#include "eval/stats.h"
#include "tools/compare.h"

namespace uavmec::tools {
namespace {

namespace fs = std::filesystem;

sim::Layout PaperLayout() {
  return sim::Layout::Generate(config::ToSimParams(config::ParseConfig("")));
}

std::string LayoutLine(const sim::Layout& layout, double shift = 0) {
  std::string sds;
  for (const auto& p : layout.sds) {
    sds += (sds.empty() ? "[" : ",[") + std::to_string(p[0] + shift) + "," + std::to_string(p[1]) +
           "]";
  }
  return R"({"type":"layout","sds":[)" + sds + "]}\n";
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/uavmec_compare_steps_" + std::to_string(getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static std::string Slurp(const std::string& path) {
    std::ifstream in(path);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  void Write(const std::string& name, const std::string& text) {
    fs::create_directories(fs::path(dir_ + "/" + name).parent_path());
    std::ofstream(dir_ + "/" + name) << text;
  }
  std::string dir_;
};

using ReadTraceTest = TempDir;

// Episode 0: SDs 0 and 1 served once each, the second flight leaving the sub-area; episode 1: SD
// 0 served twice. Jain's index is (sum x)^2 / (S sum x^2): 4 / 2S, then 4 / 4S.
TEST_F(ReadTraceTest, JainExitsAndTheFirstEpisodesPaths) {
  const sim::Layout layout = PaperLayout();
  const double S = static_cast<double>(layout.sds.size());
  Write(
      "trace.jsonl",
      LayoutLine(layout) +
          R"({"type":"step","episode":0,"slot":0,"uav":0,"pos":[1,2],"next_pos":[3,4],)"
          R"("sub_area":[0,0,500,500],"connected":[{"sd":0,"served":true},{"sd":1,"served":false}]}
{"type":"step","episode":0,"slot":1,"uav":0,"pos":[3,4],"next_pos":[600,4],)"
          R"("sub_area":[0,0,500,500],"connected":[{"sd":1,"served":true}]}
{"type":"step","episode":1,"slot":0,"uav":0,"pos":[9,9],"next_pos":[5,5],)"
          R"("sub_area":[0,0,500,500],"connected":[{"sd":0,"served":true},{"sd":0,"served":true}]}
{"type":"episode","episode":0}
)");
  const TraceFigures f = ReadTrace(dir_ + "/trace.jsonl", layout);
  EXPECT_DOUBLE_EQ(f.jain, (2 / S + 1 / S) / 2);
  EXPECT_EQ(f.boundary_exits, 1.0);
  ASSERT_EQ(f.first.paths.size(), 1u);
  ASSERT_EQ(f.first.paths[0].size(), 3u);  // the start, then each slot's end
  EXPECT_EQ(f.first.paths[0][0][0], 1.0);
  EXPECT_EQ(f.first.paths[0][2][0], 600.0);
  EXPECT_EQ(f.first.sd_offloads[0], 1.0);
  EXPECT_EQ(f.first.sd_offloads[1], 1.0);
  EXPECT_EQ(f.first.episode, "evaluation episode 0");
}

TEST_F(ReadTraceTest, RefusesAnotherLayoutAndATraceWithoutSteps) {
  const sim::Layout layout = PaperLayout();
  Write("moved.jsonl", LayoutLine(layout, 1.0));
  EXPECT_THROW(ReadTrace(dir_ + "/moved.jsonl", layout), std::runtime_error);
  Write("empty.jsonl", LayoutLine(layout));
  try {
    ReadTrace(dir_ + "/empty.jsonl", layout);
    FAIL() << "a trace without step lines was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("has no step lines"), std::string::npos) << e.what();
  }
}

using ReadCellsTest = TempDir;

TEST_F(ReadCellsTest, RefusesAMetricsFileWithoutRowsNamingIt) {
  Write("cells/ppo_s1/metrics.csv", "episodes,return,wall_s\n");
  CompareJob job;
  job.dir = dir_;
  job.seeds = 1;
  try {
    ReadCells(job, "ppo", PaperLayout());
    FAIL() << "a cell without rows was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cells/ppo_s1/metrics.csv has no rows"), std::string::npos)
        << e.what();
  }
}

// A learned cell whose evaluation is 1 in every figure but offloads and the return.
CellFiles Learned(int seed, std::vector<double> episodes, std::vector<double> ret, double wall,
                  double offloads, double extrinsic_return) {
  CellFiles c;
  c.seed = seed;
  for (const auto& name : eval::MetricNames()) c.evaluation[name] = 1.0;
  c.evaluation["offloads"] = offloads;
  c.evaluation["extrinsic_return"] = extrinsic_return;
  c.metrics["episodes"] = std::move(episodes);
  c.metrics["return"] = std::move(ret);
  c.metrics["wall_s"] = std::vector<double>(c.metrics["episodes"].size(), wall);
  c.trace.jain = 0.5;
  return c;
}

CellFiles Baseline() {
  CellFiles c;
  for (const auto& name : eval::MetricNames()) {
    c.evaluation[name] = 2.0;
    c.evaluation_ci95[name] = {1.0, 3.0};
  }
  c.evaluation["offloads"] = 7.0;
  c.evaluation_ci95["offloads"] = {6.0, 8.0};
  c.trace.jain = 0.9;
  return c;
}

// PPO over a budget of 40: seed 1 logs 4 rows (0, 5, 9, 10), seed 2 logs 5 (2, 2, 2, 4 at 36
// and 6 at 40), so the curves share min(100, 4, 5) = 4 bins of 10 episodes. The final level is
// the mean of the rows past 0.9 x 40 = 36: seed 1's 10, seed 2's 6 (its row at 36 is not past).
// Seed 1 first covers 90% of its rise from 0 in bin 3 (9): converged at 30; seed 2's curve
// (2, 2, 2, 5) never reaches 2 + 0.9 x 4: converged at the budget.
TEST(Aggregate, CurvesFiguresAndTheShownCellByHand) {
  CompareJob job;
  job.methods = {"random", "ppo"};
  job.seeds = 2;
  job.episodes = 40;
  JobFiles files;
  files.methods.push_back({"random", {Baseline()}});
  files.methods.push_back({"ppo",
                           {Learned(1, {10, 20, 30, 40}, {0, 5, 9, 10}, 70, 10, 3),
                            Learned(2, {9, 18, 27, 36, 40}, {2, 2, 2, 4, 6}, 90, 14, 1)}});
  const Comparison c = Aggregate(job, files);
  EXPECT_EQ(c.budget, 40.0);
  EXPECT_EQ(c.bins, 4);
  ASSERT_EQ(c.methods.size(), 2u);
  const MethodResult& random = c.methods[0];
  const MethodResult& ppo = c.methods[1];
  ASSERT_EQ(ppo.cells.size(), 2u);
  EXPECT_EQ(ppo.cells[0].curve, (std::vector<double>{0, 5, 9, 10}));
  EXPECT_EQ(ppo.cells[1].curve, (std::vector<double>{2, 2, 2, 5}));
  EXPECT_EQ(ppo.cells[0].figures.at(eval::kTrainFinal), 10.0);
  EXPECT_EQ(ppo.cells[0].figures.at(eval::kTrainMean), 6.0);
  EXPECT_EQ(ppo.cells[0].figures.at(eval::kTrainConverge), 30.0);
  EXPECT_EQ(ppo.cells[1].figures.at(eval::kTrainFinal), 6.0);
  EXPECT_EQ(ppo.cells[1].figures.at(eval::kTrainMean), 2.75);
  EXPECT_EQ(ppo.cells[1].figures.at(eval::kTrainConverge), 40.0);
  EXPECT_EQ(ppo.cells[0].figures.at("train_wall_s"), 70.0);
  EXPECT_EQ(ppo.cells[1].figures.at(eval::kJain), 0.5);
  EXPECT_EQ(ppo.curve.x, (std::vector<double>{5, 15, 25, 35}));
  EXPECT_EQ(ppo.curve.mean, (std::vector<double>{1, 3.5, 5.5, 7.5}));

  // A learned figure: mean and t-interval across the seeds, with the values behind it.
  const eval::Summary offloads = eval::Summarize({10, 14});
  const Figure f = ppo.figures.at("offloads");
  EXPECT_EQ(f.mean, 12.0);
  EXPECT_EQ(f.low, offloads.ci_low);
  EXPECT_EQ(f.high, offloads.ci_high);
  EXPECT_FALSE(f.across_episodes);
  EXPECT_EQ(ppo.values.at("offloads"), (std::vector<double>{10, 14}));

  // A baseline's evaluation figure is its report's interval across episodes; its trace figure
  // has no interval, and it has no training figures (its level for the claims is its return).
  const Figure r = random.figures.at("offloads");
  EXPECT_EQ(r.mean, 7.0);
  EXPECT_EQ(r.low, 6.0);
  EXPECT_EQ(r.high, 8.0);
  EXPECT_TRUE(r.across_episodes);
  EXPECT_EQ(random.values.at("offloads"), (std::vector<double>{7}));
  EXPECT_EQ(random.figures.at(eval::kJain).mean, 0.9);
  EXPECT_TRUE(std::isnan(random.figures.at(eval::kJain).low));
  EXPECT_EQ(random.figures.count(eval::kTrainFinal), 0u);
  EXPECT_EQ(random.cells[0].figures.at(eval::kTrainFinal), 2.0);
  EXPECT_TRUE(random.curve.x.empty());

  // No DPPOIL: Fig. 3(c) shows the first learned method, at its cell of median return (of two,
  // the lower: seed 2).
  EXPECT_EQ(c.shown, 1u);
  EXPECT_EQ(c.shown_cell, 1u);
  EXPECT_EQ(c.learned, (std::vector<std::string>{"ppo"}));
  EXPECT_EQ(c.not_run, (std::vector<std::string>{"dppoil", "mappo", "ddpg", "maddpg"}));
  EXPECT_EQ(c.options.converge_abs, 4.0);
  EXPECT_EQ(c.claims.size(), 9u);
  EXPECT_TRUE(c.options.notes.empty());
}

TEST(Aggregate, ShowsDppoilAndCountsTheBinsItLeadsPpo) {
  CompareJob job;
  job.methods = {"ppo", "dppoil"};
  job.seeds = 1;
  job.episodes = 30;
  JobFiles files;
  // Above in bin 2, below in bin 1, level in bin 3 (which does not count).
  files.methods.push_back({"ppo", {Learned(1, {10, 20, 30}, {1, 1, 1}, 1, 1, 1)}});
  files.methods.push_back({"dppoil", {Learned(1, {10, 20, 30}, {0, 2, 1}, 1, 1, 1)}});
  const Comparison c = Aggregate(job, files);
  EXPECT_EQ(c.shown, 1u);
  ASSERT_EQ(c.options.notes.count("C2"), 1u);
  EXPECT_EQ(c.options.notes.at("C2"),
            (std::vector<std::string>{"DPPOIL's mean curve above PPO's in 1 of 3 bins"}));
  EXPECT_EQ(c.not_run, (std::vector<std::string>{"mappo", "ddpg", "maddpg", "random"}));
}

// Without DPPOIL Fig. 3(c) shows the first learned method; with none, the first method (and the
// curves keep the full grid of 100 bins).
TEST(Aggregate, ShowsTheFirstLearnedMethodElseTheFirstMethod) {
  CompareJob job;
  job.methods = {"expert", "ppo", "mappo"};
  job.seeds = 1;
  job.episodes = 100;
  JobFiles files;
  files.methods.push_back({"expert", {Baseline()}});
  files.methods.push_back({"ppo", {Learned(1, {100}, {1}, 1, 1, 1)}});
  files.methods.push_back({"mappo", {Learned(1, {100}, {1}, 1, 1, 1)}});
  EXPECT_EQ(Aggregate(job, files).shown, 1u);

  job.methods = {"expert", "random"};
  files.methods.resize(1);
  files.methods.push_back({"random", {Baseline()}});
  const Comparison c = Aggregate(job, files);
  EXPECT_EQ(c.bins, 100);
  EXPECT_EQ(c.shown, 0u);
  EXPECT_TRUE(c.learned.empty());
  EXPECT_THROW(Aggregate(job, JobFiles{}), std::invalid_argument);
}

// The job's floor by hand: cells of 1 and 3 TFLOP measured at 100 and 120 GFLOP/s; their median
// rate is 110, so on 2 cores the job's floor is 4e12 / (110e9 x 2) = 18.18 s, against 40 s of
// training wall time 0.4545. A cell without floor figures leaves the job's floor unknown.
TEST(Aggregate, TheJobsFloorIsItsFlopOverTheMedianRateTimesTheCores) {
  CompareJob job;
  job.methods = {"ppo"};
  job.seeds = 2;
  job.episodes = 10;
  job.cores = 2;
  job.train_wall_s = 40;
  JobFiles files;
  CellFiles a = Learned(1, {10}, {1}, 30, 1, 1), b = Learned(2, {10}, {1}, 35, 1, 1);
  a.floor = {{"flop", 1e12}, {"gemm_gflops", 100}, {"threads", 1}, {"wall_fraction", 0.25}};
  b.floor = {{"flop", 3e12}, {"gemm_gflops", 120}, {"threads", 1}, {"wall_fraction", 0.5}};
  files.methods.push_back({"ppo", {a, b}});
  const Comparison c = Aggregate(job, files);
  EXPECT_EQ(c.floor.cells, 2);
  EXPECT_EQ(c.floor.cells_without, 0);
  EXPECT_EQ(c.floor.flop, 4e12);
  EXPECT_EQ(c.floor.gemm_gflops, 110);
  EXPECT_DOUBLE_EQ(c.floor.floor_s, 4e12 / (110e9 * 2));
  EXPECT_DOUBLE_EQ(c.floor.fraction, 4e12 / (110e9 * 2) / 40);
  EXPECT_EQ(c.methods[0].cells[1].figures.at("wall_floor_fraction"), 0.5);
  EXPECT_EQ(c.methods[0].cells[0].figures.at("train_flop"), 1e12);

  files.methods[0].cells[1].floor.clear();
  const Comparison without = Aggregate(job, files);
  EXPECT_EQ(without.floor.cells_without, 1);
  EXPECT_TRUE(std::isnan(without.floor.fraction));
}

using FromResultsTest = TempDir;

// results.json read back judges the claims as the job did: the same measurements (every figure
// results.json carries), the same verdicts, the same results.md; the config is named as given.
TEST_F(FromResultsTest, RoundTripsAJobsTablesAndVerdicts) {
  CompareJob job;
  job.dir = dir_;
  job.methods = {"random", "ppo", "mappo"};
  job.seeds = 2;
  job.episodes = 40;
  job.source_config = "/somewhere/deploy/configs/paper.pbtxt";
  JobFiles files;
  files.methods.push_back({"random", {Baseline()}});
  files.methods.push_back({"ppo",
                           {Learned(1, {10, 20, 30, 40}, {0, 5, 9, 10}, 70, 10, 3),
                            Learned(2, {9, 18, 27, 36, 40}, {2, 2, 2, 4, 6}, 90, 14, 1)}});
  files.methods.push_back({"mappo",
                           {Learned(1, {10, 20, 30, 40}, {0, 4, 8, 9}, 70, 11, 2),
                            Learned(2, {10, 20, 30, 40}, {1, 2, 3, 5}, 90, 13, 2)}});
  const Comparison c = Aggregate(job, files);
  WriteResults(job, c);
  const std::string first = Slurp(dir_ + "/results.md");

  CompareJob again;
  again.dir = dir_;
  again.source_config = "deploy/configs/paper.pbtxt";
  const Comparison back =
      ComparisonFromResults(dir_ + "/results.json", {{"C2", {"a note"}}}, &again);
  EXPECT_EQ(again.methods, job.methods);
  EXPECT_EQ(again.seeds, 2);
  EXPECT_EQ(again.episodes, 40);
  EXPECT_EQ(back.bins, 4);
  EXPECT_EQ(back.learned, c.learned);
  EXPECT_EQ(back.not_run, c.not_run);
  EXPECT_EQ(back.options.converge_abs, 4.0);
  for (const auto& method : {"random", "ppo", "mappo"}) {
    for (const auto& [figure, values] : back.measured.at(method)) {
      ASSERT_EQ(c.measured.at(method).count(figure), 1u) << method << " " << figure;
      EXPECT_EQ(values, c.measured.at(method).at(figure)) << method << " " << figure;
    }
  }
  EXPECT_EQ(back.measured.at("random").at(eval::kTrainFinal), (std::vector<double>{2}));
  ASSERT_EQ(back.claims.size(), c.claims.size());
  for (std::size_t k = 0; k < c.claims.size(); ++k) {
    EXPECT_EQ(back.claims[k].VerdictText(), c.claims[k].VerdictText()) << c.claims[k].id;
  }
  EXPECT_EQ(back.claims[1].notes, std::vector<std::string>{"a note"});
  WriteResults(again, back);
  const std::string second = Slurp(dir_ + "/results.md");
  EXPECT_NE(second.find("config `deploy/configs/paper.pbtxt`"), std::string::npos) << second;
  // The tables and verdicts, without the floor section: a job judged again does not re-read its
  // cells' learner summaries, so it has no floor figures of its own (results.json keeps them).
  auto body = [](const std::string& md) {
    std::string b = md.substr(md.find("\n\nLearned methods"));
    const auto floor = b.find("\n\nFloor fraction"), figures = b.find("\n\nFigures: ");
    if (floor != std::string::npos && figures != std::string::npos && floor < figures)
      b.erase(floor, figures - floor);
    return b;
  };
  EXPECT_EQ(body(second), body(first));
}

TEST_F(FromResultsTest, NamesTheFileAndWhatItLacks) {
  Write("results.json", R"({"episodes": 40, "seeds": 2})");
  CompareJob job;
  try {
    ComparisonFromResults(dir_ + "/results.json", {}, &job);
    FAIL() << "a results.json without evaluation was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir_ + "/results.json: "), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace uavmec::tools
