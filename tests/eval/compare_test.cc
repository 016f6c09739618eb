// The comparison's statistics (Welch's t-test, Student-t intervals, Jain's index) against values
// from textbook tables and hand computation, and the claim verdicts on synthetic measurements.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>

#include "eval/claims.h"
#include "eval/csv.h"
#include "eval/report.h"
#include "eval/stats.h"

namespace uavmec::eval {
namespace {

TEST(StudentT, QuantilesMatchTheTable) {
  // Two-sided 95% critical values of any t table.
  EXPECT_NEAR(StudentTQuantile(0.975, 1), 12.706, 5e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 4), 2.776, 5e-4);
  EXPECT_NEAR(StudentTQuantile(0.975, 10), 2.228, 5e-4);
  EXPECT_NEAR(StudentTQuantile(0.95, 5), 2.015, 5e-4);
}

TEST(WelchTest, MatchesAHandComputation) {
  // a: mean 3, variance 2.5; b: mean 6, variance 10; n = 5 each. se^2 = 0.5 + 2 = 2.5,
  // t = -3 / sqrt(2.5) = -1.8974, df = 2.5^2 / (0.5^2 / 4 + 2^2 / 4) = 5.8824, and the two-sided
  // p-value 0.10753 (t distribution integrated numerically; R's t.test gives the same).
  const WelchResult r = WelchTest({1, 2, 3, 4, 5}, {2, 4, 6, 8, 10});
  ASSERT_TRUE(r.valid);
  EXPECT_DOUBLE_EQ(r.diff, -3.0);
  EXPECT_NEAR(r.t, -1.8973666, 1e-6);
  EXPECT_NEAR(r.df, 5.8823529, 1e-6);
  EXPECT_NEAR(r.p, 0.1075312, 1e-6);
  const double half = StudentTQuantile(0.975, r.df) * std::sqrt(2.5);
  EXPECT_NEAR(r.ci_low, -3.0 - half, 1e-9);
  EXPECT_NEAR(r.ci_high, -3.0 + half, 1e-9);
  EXPECT_GT(r.ci_high, 0.0);  // p > 0.05: the interval holds 0
}

TEST(WelchTest, AgainstAConstantItIsTheOneSampleTest) {
  // b is one value (a baseline's single evaluation): t = 3 / sqrt(2.5 / 5) = 4.2426 with 4 df,
  // p = 0.013236; the interval is mean(a) - b -/+ t_{0.975, 4} sqrt(2.5 / 5), t_{0.975, 4} = 2.776.
  const WelchResult r = WelchTest({1, 2, 3, 4, 5}, {0});
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.t, 4.2426407, 1e-6);
  EXPECT_NEAR(r.df, 4.0, 1e-12);
  EXPECT_NEAR(r.p, 0.0132356, 1e-6);
  EXPECT_NEAR(r.ci_low, 3.0 - 2.7764451 * std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(r.ci_high, 3.0 + 2.7764451 * std::sqrt(0.5), 1e-6);
  // The same interval as the one-sample Student-t interval of a, shifted by b.
  const Summary s = Summarize({1, 2, 3, 4, 5});
  EXPECT_NEAR(r.ci_low, s.ci_low, 1e-9);
  // Swapping the sides negates t and the interval.
  const WelchResult q = WelchTest({0}, {1, 2, 3, 4, 5});
  EXPECT_NEAR(q.t, -r.t, 1e-12);
  EXPECT_NEAR(q.ci_high, -r.ci_low, 1e-9);
  EXPECT_NEAR(q.p, r.p, 1e-12);
}

TEST(WelchTest, DegenerateSamples) {
  EXPECT_FALSE(WelchTest({1}, {2}).valid);  // no variance anywhere
  EXPECT_FALSE(WelchTest({}, {1, 2}).valid);
  const WelchResult same = WelchTest({2, 2, 2}, {2, 2});
  ASSERT_TRUE(same.valid);
  EXPECT_EQ(same.p, 1.0);
  const WelchResult apart = WelchTest({3, 3, 3}, {2, 2});
  ASSERT_TRUE(apart.valid);
  EXPECT_EQ(apart.p, 0.0);
  EXPECT_EQ(apart.ci_low, 1.0);
  EXPECT_EQ(apart.ci_high, 1.0);
}

// The learning curves' smoothing (uavmec_plot --smooth): a window of 3 over 1, 2, 3, 10, 20 is
// 1, 1.5, 2, 5, 11; a window of 1 (or less) is the curve itself.
TEST(TrailingMean, EachPointIsTheMeanOfTheLastWindowRows) {
  const std::vector<double> v = {1, 2, 3, 10, 20};
  EXPECT_EQ(TrailingMean(v, 3), (std::vector<double>{1, 1.5, 2, 5, 11}));
  EXPECT_EQ(TrailingMean(v, 1), v);
  EXPECT_EQ(TrailingMean(v, 0), v);
  EXPECT_EQ(TrailingMean(v, 10), (std::vector<double>{1, 1.5, 2, 4, 7.2}));
  EXPECT_TRUE(TrailingMean({}, 3).empty());
}

// diff 1, both sd 1: se(n) = sqrt(2 / n) and df = 2 (n - 1). p < 0.05 needs sqrt(n / 2) >=
// t_{0.975, 2n-2}: n = 8 gives 2 < 2.1448 (14 df), n = 9 gives 2.1213 >= 2.1199 (16 df). 80%
// power adds t_{0.8}: n = 16 gives 2.8284 < 2.0423 + 0.8538 (30 df), n = 17 gives 2.9155 >=
// 2.0369 + 0.8530 (32 df).
TEST(SeedsToDecide, ByHandAtTheEdges) {
  EXPECT_EQ(SeedsToDecide(1, 1, 1, 0.5), 9);
  EXPECT_EQ(SeedsToDecide(-1, 1, 1, 0.5), 9);  // the sign does not matter
  EXPECT_EQ(SeedsToDecide(1, 1, 1, 0.8), 17);
  // Twice the difference needs about a quarter of the seeds: sqrt(n / 2) * 2 >= t: n = 4
  // gives 2.828 >= t_{0.975, 6} = 2.447; n = 3 gives 2.449 < t_{0.975, 4} = 2.776.
  EXPECT_EQ(SeedsToDecide(2, 1, 1, 0.5), 4);
  EXPECT_EQ(SeedsToDecide(0, 1, 1, 0.5), -1);
  EXPECT_EQ(SeedsToDecide(1, 0, 0, 0.5), -1);
  EXPECT_EQ(SeedsToDecide(1e-6, 1, 1, 0.5, 1000), -1);  // beyond max_n
}

// The distance to the edge each relation's interval must clear, m = 1.
TEST(DecisionAt, EachRelationTowardsItsEdge) {
  using R = Relation;
  using V = Verdict;
  struct Case {
    R relation;
    double d;
    V towards;
    double distance;
  };
  const Case cases[] = {
      {R::kAbove, 0.3, V::kConfirmed, 0.3},       {R::kAbove, -0.3, V::kContradicted, 0.3},
      {R::kBelow, -0.3, V::kConfirmed, 0.3},      {R::kBelow, 0.3, V::kContradicted, 0.3},
      {R::kNotAbove, 0.3, V::kContradicted, 0.3},  // above, if inside the margin, comes first
      {R::kNotAbove, -0.3, V::kConfirmed, 1.3},   {R::kNotBelow, -0.3, V::kContradicted, 0.3},
      {R::kNotBelow, 0.3, V::kConfirmed, 1.3},    {R::kSameAs, -0.25, V::kConfirmed, 0.75},
      {R::kSameAs, 1.5, V::kContradicted, 0.5},   {R::kFarBelow, -1.5, V::kConfirmed, 0.5},
      {R::kFarBelow, 0.5, V::kContradicted, 0.5},
  };
  for (const auto& c : cases) {
    const Decision at = DecisionAt(c.relation, c.d, 1.0);
    EXPECT_EQ(at.towards, c.towards) << static_cast<int>(c.relation) << " d = " << c.d;
    EXPECT_DOUBLE_EQ(at.distance, c.distance) << static_cast<int>(c.relation) << " d = " << c.d;
  }
  // Below, but not far below: the interval tends to inside the margin, no number of seeds decides.
  EXPECT_EQ(DecisionAt(R::kFarBelow, -0.5, 1.0).towards, V::kNotReproduced);
  EXPECT_TRUE(std::isnan(DecisionAt(R::kFarBelow, -0.5, 1.0).distance));
  EXPECT_EQ(DecisionAt(R::kAbove, 0, 1.0).towards, V::kNotReproduced);
}

TEST(JainIndex, EqualSharesAndOneTakesAll) {
  EXPECT_DOUBLE_EQ(JainIndex({3, 3, 3, 3}), 1.0);
  EXPECT_DOUBLE_EQ(JainIndex({1, 0, 0, 0}), 0.25);
  EXPECT_DOUBLE_EQ(JainIndex({1, 2, 3}), 36.0 / 42.0);
  EXPECT_TRUE(std::isnan(JainIndex({0, 0})));
}

WelchResult Interval(double lo, double hi) {
  WelchResult r;
  r.valid = true;
  r.ci_low = lo;
  r.ci_high = hi;
  r.diff = 0.5 * (lo + hi);
  return r;
}

TEST(Judge, EachRelationAgainstItsMargin) {
  using R = Relation;
  using V = Verdict;
  const double m = 1.0;
  struct Case {
    R relation;
    double lo, hi;
    V expected;
    bool inside_margin;
  };
  const Case cases[] = {
      {R::kAbove, 0.5, 3, V::kConfirmed, false},        // clearly above 0
      {R::kAbove, 0.1, 0.5, V::kConfirmed, false},      // significant, if small, wins
      {R::kAbove, -0.5, 0.8, V::kNotReproduced, true},  // at most negligibly above
      {R::kAbove, -3, -1, V::kContradicted, false},     // significantly below
      {R::kAbove, -0.5, 2, V::kNotReproduced, false},   // could be either
      {R::kBelow, -3, -0.5, V::kConfirmed, false},
      {R::kBelow, -0.8, 0.5, V::kNotReproduced, true},
      {R::kBelow, 0.2, 0.5, V::kContradicted, false},
      {R::kBelow, -2, 0.5, V::kNotReproduced, false},
      {R::kNotAbove, -2, 0.8, V::kConfirmed, false},      // at most negligibly above
      {R::kNotAbove, 0.2, 0.8, V::kContradicted, false},  // significantly above, if little
      {R::kNotAbove, -0.5, 1.5, V::kNotReproduced, false},
      {R::kNotBelow, -0.8, 2, V::kConfirmed, false},
      {R::kNotBelow, -2, -0.2, V::kContradicted, false},
      {R::kNotBelow, -1.5, 0.5, V::kNotReproduced, false},
      {R::kSameAs, -0.9, 0.9, V::kConfirmed, false},
      {R::kSameAs, 1.2, 3, V::kContradicted, false},
      {R::kSameAs, -3, -1.2, V::kContradicted, false},
      {R::kSameAs, 0.5, 1.5, V::kNotReproduced, false},  // significant, not beyond the margin
      {R::kFarBelow, -5, -1.5, V::kConfirmed, false},
      {R::kFarBelow, -0.9, -0.2, V::kNotReproduced, true},  // below, but not far
      {R::kFarBelow, 0.1, 2, V::kContradicted, false},      // significantly above
      {R::kFarBelow, -0.9, 2, V::kNotReproduced, true},     // not far below either way
      {R::kFarBelow, -2, -0.5, V::kNotReproduced, false},
  };
  for (const auto& c : cases) {
    bool inside = !c.inside_margin;
    EXPECT_EQ(Judge(c.relation, Interval(c.lo, c.hi), m, &inside), c.expected)
        << "relation " << static_cast<int>(c.relation) << " [" << c.lo << ", " << c.hi << "]";
    EXPECT_EQ(inside, c.inside_margin)
        << "relation " << static_cast<int>(c.relation) << " [" << c.lo << ", " << c.hi << "]";
  }
  WelchResult invalid;
  EXPECT_EQ(Judge(R::kAbove, invalid, m), V::kNotReproduced);
}

TEST(Judge, TheThreeWords) {
  EXPECT_STREQ(VerdictWord(Verdict::kConfirmed), "confirmed");
  EXPECT_STREQ(VerdictWord(Verdict::kContradicted), "contradicted");
  EXPECT_STREQ(VerdictWord(Verdict::kNotReproduced), "not reproduced");
  EXPECT_STREQ(VerdictWord(Verdict::kNotRun), "not run");
}

// Five seeds around `mean`, spread +-2.
std::vector<double> Seeds(double mean) { return {mean - 2, mean - 1, mean, mean + 1, mean + 2}; }

TEST(Compare, MarginIsRelativeToTheSecondMethod) {
  Measurements m;
  m["dppoil"]["offloads"] = Seeds(470.5);
  m["ppo"]["offloads"] = Seeds(470);
  Comparison c;
  c.a = "dppoil";
  c.b = "ppo";
  c.metric = "offloads";
  c.relation = Relation::kAbove;
  c.margin_rel = 0.01;  // 4.7 offloads
  const PartResult r = Compare(m, c);
  EXPECT_NEAR(r.margin, 4.7, 1e-12);
  EXPECT_EQ(r.verdict, Verdict::kNotReproduced);  // the interval [-1.8, 2.8] lies under 4.7
  EXPECT_TRUE(r.inside_margin);
  c.margin_rel = 0;
  const PartResult noise = Compare(m, c);
  EXPECT_EQ(noise.verdict, Verdict::kNotReproduced);
  EXPECT_FALSE(noise.inside_margin);
  c.b = "ddpg";
  const PartResult missing = Compare(m, c);
  EXPECT_EQ(missing.verdict, Verdict::kNotRun);
  EXPECT_EQ(missing.missing, std::vector<std::string>{"ddpg"});
}

// Returns are negative: the margin is relative to the baseline's size, |mean_b| = 1000, so 1%
// is 10, and a difference of 5 (interval [2.7, 7.3]) is "the same as" within it.
TEST(Compare, MarginIsRelativeToTheSizeOfANegativeBaseline) {
  Measurements m;
  m["mappo"]["extrinsic_return"] = Seeds(-995);
  m["ppo"]["extrinsic_return"] = Seeds(-1000);
  Comparison c;
  c.a = "mappo";
  c.b = "ppo";
  c.metric = "extrinsic_return";
  c.relation = Relation::kSameAs;
  c.margin_rel = 0.01;
  const PartResult r = Compare(m, c);
  EXPECT_NEAR(r.margin, 10.0, 1e-9);
  EXPECT_EQ(r.verdict, Verdict::kConfirmed);
}

// The comparison tool reads run columns by name; a row whose cell count differs from the
// header's (a torn or foreign line) is refused with its line number (the header is line 1), and
// so is a column the file lacks.
TEST(ReadCsvColumns, ByNameAndRefusingARowOfAnotherWidth) {
  const std::string path = ::testing::TempDir() + "/uavmec_csv_" + std::to_string(getpid());
  auto write = [&](const char* text) { std::ofstream(path) << text; };
  write("update,return,offloads\n1,-5.5,40\n2,-4,41\n");
  const auto cols = ReadCsvColumns(path, {"offloads", "return"});
  EXPECT_EQ(cols.at("offloads"), (std::vector<double>{40, 41}));
  EXPECT_EQ(cols.at("return"), (std::vector<double>{-5.5, -4}));
  auto error = [&](const std::vector<std::string>& names) {
    try {
      ReadCsvColumns(path, names);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error({"E_total"}), path + " has no column 'E_total'");
  write("update,return,offloads\n1,-5.5,40\n2,-4,41,7\n");
  EXPECT_EQ(error({"return"}), path + ":3: 4 cells, header has 3");
  write("update,return,offloads\n1,-5.5\n");
  EXPECT_EQ(error({"return"}), path + ":2: 2 cells, header has 3");
  std::remove(path.c_str());
}

TEST(Combine, ContradictedWinsThenNotRunThenNotReproduced) {
  auto claim = [](std::vector<std::pair<Verdict, std::string>> parts) {
    ClaimResult c;
    for (auto& [v, missing] : parts) {
      PartResult p;
      p.verdict = v;
      if (!missing.empty()) p.missing = {missing};
      c.parts.push_back(p);
    }
    Combine(&c);
    return c;
  };
  EXPECT_EQ(claim({{Verdict::kConfirmed, ""}, {Verdict::kConfirmed, ""}}).VerdictText(),
            "confirmed");
  EXPECT_EQ(claim({{Verdict::kConfirmed, ""}, {Verdict::kNotReproduced, ""}}).VerdictText(),
            "not reproduced");
  EXPECT_EQ(claim({{Verdict::kConfirmed, ""},
                   {Verdict::kNotRun, "maddpg"},
                   {Verdict::kNotRun, "ddpg"},
                   {Verdict::kNotRun, "ddpg"}})
                .VerdictText(),
            "not tested: not run (ddpg, maddpg)");
  EXPECT_EQ(claim({{Verdict::kContradicted, ""}, {Verdict::kNotRun, "ddpg"}}).VerdictText(),
            "contradicted (not run: ddpg)");
  EXPECT_EQ(claim({{Verdict::kContradicted, ""}, {Verdict::kNotReproduced, ""}}).VerdictText(),
            "contradicted");
  EXPECT_EQ(claim({{Verdict::kNotReproduced, ""}, {Verdict::kNotRun, "ddpg"}}).VerdictText(),
            "not tested: not run (ddpg)");
}

const ClaimResult& Find(const std::vector<ClaimResult>& claims, const std::string& id) {
  for (const auto& c : claims) {
    if (c.id == id) return c;
  }
  throw std::runtime_error("no claim " + id);
}

TEST(PaperClaims, VerdictsOnSyntheticMeasurements) {
  Measurements m;
  // DPPOIL offloads more, with more total delay and energy and less average delay than PPO;
  // MAPPO is worse than PPO; nobody leaves their sub-area; Random is a single evaluation.
  m["dppoil"]["offloads"] = Seeds(500);
  m["ppo"]["offloads"] = Seeds(450);
  m["mappo"]["offloads"] = Seeds(440);
  m["random"]["offloads"] = {268};
  m["dppoil"]["T_total"] = Seeds(450);
  m["ppo"]["T_total"] = Seeds(400);
  m["dppoil"]["avg_delay"] = {0.80, 0.81, 0.82, 0.81, 0.80};
  m["ppo"]["avg_delay"] = {0.90, 0.91, 0.92, 0.91, 0.90};
  m["dppoil"]["E_total"] = Seeds(100000);
  m["ppo"]["E_total"] = Seeds(90000);
  m["ppo"]["extrinsic_return"] = Seeds(13800);
  m["mappo"]["extrinsic_return"] = Seeds(13500);
  m["ppo"][kTrainFinal] = Seeds(13800);
  m["mappo"][kTrainFinal] = Seeds(13600);
  m["dppoil"][kBoundaryExits] = {0, 0, 0, 0, 0};
  m["dppoil"][kJain] = {0.60, 0.61, 0.62, 0.61, 0.60};
  m["ppo"][kJain] = {0.60, 0.61, 0.60, 0.61, 0.60};
  m["random"][kJain] = {0.40};
  m["dppoil"]["F_total"] = Seeds(400);
  m["ppo"]["F_total"] = Seeds(398);
  m["random"]["F_total"] = {200};
  ClaimOptions o;
  o.converge_abs = 400;
  const auto claims = JudgePaperClaims(m, o);
  ASSERT_EQ(claims.size(), 9u);
  EXPECT_EQ(Find(claims, "C3").VerdictText(), "confirmed");  // MAPPO not better than PPO
  EXPECT_EQ(Find(claims, "C5").VerdictText(), "not tested: not run (ddpg, maddpg)");
  EXPECT_EQ(Find(claims, "C6").VerdictText(), "confirmed");
  EXPECT_EQ(Find(claims, "C7").VerdictText(), "confirmed");
  EXPECT_EQ(Find(claims, "C8").VerdictText(), "not tested: not run (ddpg, maddpg)");
  EXPECT_EQ(Find(claims, "C9").VerdictText(), "confirmed");
  EXPECT_EQ(Find(claims, "C4").VerdictText(), "not tested: not run (ddpg, maddpg)");

  // A claim contradicted on the methods that ran is contradicted, whatever else is missing.
  m["dppoil"]["offloads"] = Seeds(440);
  EXPECT_EQ(Find(JudgePaperClaims(m, o), "C5").VerdictText(),
            "contradicted (not run: ddpg, maddpg)");
  m["dppoil"][kBoundaryExits] = {0, 0, 1, 0, 0};
  EXPECT_EQ(Find(JudgePaperClaims(m, o), "C9").VerdictText(), "contradicted");
  // Without DPPOIL every claim about it is not run.
  m.erase("dppoil");
  const auto without = JudgePaperClaims(m, o);
  EXPECT_EQ(Find(without, "C6").VerdictText(), "not tested: not run (dppoil)");
  EXPECT_EQ(Find(without, "C9").VerdictText(), "not tested: not run (dppoil)");
}

TEST(PaperClaims, TableHasARowPerClaim) {
  Measurements m;
  m["ppo"][kTrainFinal] = Seeds(13800);
  m["mappo"][kTrainFinal] = Seeds(13600);
  const std::string table = ClaimsTable(JudgePaperClaims(m, ClaimOptions{}));
  for (int i = 1; i <= 9; ++i) {
    EXPECT_NE(table.find("| C" + std::to_string(i) + " |"), std::string::npos) << i;
  }
  EXPECT_NE(table.find("**confirmed**"), std::string::npos);  // C3
  EXPECT_NE(table.find("13,600 [13,598, 13,602] vs 13,800 [13,798, 13,802]"), std::string::npos);
}

TEST(FormatNumber, ThousandsAndSignificantDigits) {
  EXPECT_EQ(FormatNumber(13800), "13,800");
  EXPECT_EQ(FormatNumber(1234567), "1,234,567");
  EXPECT_EQ(FormatNumber(-105380.4), "-105,380");
  EXPECT_EQ(FormatNumber(469.71), "469.7");
  EXPECT_EQ(FormatNumber(0.91234), "0.9123");
  EXPECT_EQ(FormatNumber(NAN), "n/a");
}

}  // namespace
// Hand-made figures for all nine claims. Learned methods: five seeds spread +-2 around a level
// near 10,000 (1% = 100, 0.5% = 50, "far" = 1,000), so the interval of a difference of two
// methods is d +- 2.306 (Welch, 8 df, se 1) and is decided by d alone.
Measurements SensitivityFigures() {
  Measurements m;
  for (const char* p : {"dppoil", "ppo", "mappo"}) {
    m[p][kTrainConverge] = Seeds(2000);  // the same speed, inside the 400-episode margin
    m[p][kTrainMean] = Seeds(10000);
  }
  // DDPG and MADDPG 3% below the PPO family over the run, and 5% in evaluation: below, not far.
  m["ddpg"][kTrainMean] = m["maddpg"][kTrainMean] = Seeds(9700);
  m["ppo"]["extrinsic_return"] = Seeds(10000);
  m["ddpg"]["extrinsic_return"] = m["maddpg"]["extrinsic_return"] = Seeds(9500);
  m["mappo"]["extrinsic_return"] = Seeds(10200);  // C8: MAPPO significantly above PPO
  // Final levels: DDPG ends 100 above DPPOIL (C2 contradicted); MAPPO level with PPO (C3 rests
  // on the margin); MADDPG below DDPG.
  m["dppoil"][kTrainFinal] = m["ppo"][kTrainFinal] = m["mappo"][kTrainFinal] = Seeds(10000);
  m["ddpg"][kTrainFinal] = Seeds(10100);
  m["maddpg"][kTrainFinal] = Seeds(9900);
  m["random"][kTrainFinal] = {5000};
  // DPPOIL offloads 10 more than every other method and Random's 200 (C5, C7).
  m["dppoil"]["offloads"] = Seeds(410);
  for (const char* p : {"ppo", "mappo", "ddpg", "maddpg"}) m[p]["offloads"] = Seeds(400);
  m["random"]["offloads"] = {200};
  // C6: no difference in either delay.
  m["dppoil"]["T_total"] = m["ppo"]["T_total"] = Seeds(400);
  m["dppoil"]["avg_delay"] = m["ppo"]["avg_delay"] = {0.90, 0.91, 0.92, 0.91, 0.90};
  m["dppoil"]["E_total"] = Seeds(100000);
  m["ppo"]["E_total"] = Seeds(90000);
  m["dppoil"][kBoundaryExits] = {0, 0, 0, 0, 0};
  m["dppoil"][kJain] = {0.60, 0.61, 0.62, 0.61, 0.60};
  m["ppo"][kJain] = {0.60, 0.61, 0.60, 0.61, 0.60};
  m["random"][kJain] = {0.40};
  // F_total (the paper's fairness): DPPOIL 1 below PPO's 400, d = -1 +- 2.3, so "not below"
  // (lo > -m) holds at m = 1% (4) and not at 0.5% (2) or 0; Random's 200 far below.
  m["dppoil"]["F_total"] = Seeds(399);
  m["ppo"]["F_total"] = Seeds(400);
  m["random"]["F_total"] = {200};
  return m;
}

TEST(Sensitivity, EveryCellOfTheTable) {
  ClaimOptions o;
  o.converge_abs = 400;
  const auto readings = SensitivityReadings(o);
  ASSERT_EQ(readings.size(), 6u);
  EXPECT_EQ(readings[0].label, "far = 10%, m = 0%");
  EXPECT_EQ(readings[1].label, "far = 10%, m = 0.5%");
  EXPECT_EQ(readings[2].label, "far = 10%, m = 1%");
  EXPECT_EQ(readings[3].label, "plain, m = 0%");
  EXPECT_EQ(readings[5].label, "plain, m = 1%");
  const std::string C = "confirmed", X = "contradicted", N = "not reproduced";
  // Columns: far 10% at m = 0, 0.5%, 1%; plain at m = 0, 0.5%, 1%.
  const std::map<std::string, std::vector<std::string>> expected = {
      {"C1", {N, N, N, C, C, C}},  // 3% below is below, not far below
      {"C2", {X, X, X, X, X, X}},  // DDPG's final level significantly above DPPOIL's
      {"C3", {N, C, C, N, C, C}},  // "not above" holds only with a margin: d = 0 +- 2.3
      {"C4", {N, N, N, C, C, C}},  // 5% below PPO: markedly only under the plain reading
      {"C5", {C, C, C, C, C, C}},
      {"C6", {N, N, N, N, N, N}},  // no difference at all, whatever the margin
      {"C7", {C, C, C, C, C, C}},
      {"C8", {X, X, X, X, X, X}},  // MAPPO significantly above PPO
      {"C9", {N, N, C, N, N, C}},  // F_total 1 below PPO's 400: not below only at m = 1%
  };
  const auto judged = JudgeSensitivity(SensitivityFigures(), o);
  ASSERT_EQ(judged.size(), 6u);
  for (std::size_t r = 0; r < judged.size(); ++r) {
    ASSERT_EQ(judged[r].size(), 9u);
    for (const auto& claim : judged[r]) {
      EXPECT_EQ(claim.VerdictText(), expected.at(claim.id).at(r))
          << claim.id << " under " << readings[r].label;
    }
  }
  // The headline reading is the column far = 10%, m = 1%: the same verdicts as JudgePaperClaims.
  const auto headline = JudgePaperClaims(SensitivityFigures(), o);
  for (std::size_t c = 0; c < headline.size(); ++c) {
    EXPECT_EQ(headline[c].VerdictText(), judged[2][c].VerdictText()) << headline[c].id;
  }
  const std::string table = SensitivityTable(SensitivityFigures(), o);
  EXPECT_NE(table.find("| claim | far = 10%, m = 0% | far = 10%, m = 0.5% | far = 10%, m = 1% | "
                       "plain, m = 0% | plain, m = 0.5% | plain, m = 1% |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| C3 | not reproduced | confirmed | confirmed | not reproduced | "
                       "confirmed | confirmed |"),
            std::string::npos)
      << table;
}

// The claims table says why a part is not reproduced: C1's DDPG parts lie inside the "far"
// margin, and so does C6's total delay (0 +- 2.3 under its 4 s); C6's average delay (0 +- 0.0122
// against a margin of 0.00908) lies inside the noise.
TEST(PaperClaims, TableSaysWhyAPartIsNotReproduced) {
  ClaimOptions o;
  o.converge_abs = 400;
  const std::string table = ClaimsTable(JudgePaperClaims(SensitivityFigures(), o));
  EXPECT_NE(table.find("m = 1,000: not reproduced (inside the margin)"), std::string::npos)
      << table;
  EXPECT_NE(table.find("m = 4: not reproduced (inside the margin)"), std::string::npos) << table;
  EXPECT_NE(table.find("m = 0.00908: not reproduced (inside the noise)"), std::string::npos)
      << table;
  EXPECT_NE(table.find("**contradicted**"), std::string::npos);
  // Only C6's average delay is inside the noise: d = 0 decides at no number of seeds. C2's
  // DPPOIL-above-MAPPO and -PPO parts (d = 0 too) lie inside the margin and are left out.
  const std::string seeds = SeedsToDecideTable(JudgePaperClaims(SensitivityFigures(), o));
  EXPECT_NE(seeds.find("| C6 | DPPOIL below PPO, average delay (s) | 0 | 0.00908 | 0.008367, "
                       "0.008367 | 5, 5 | inside the margin | - | - |"),
            std::string::npos)
      << seeds;
}

}  // namespace uavmec::eval
