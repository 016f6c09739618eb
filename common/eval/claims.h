// The paper's claims (Liu et al., Sec. IV; C1-C9 of the comparison run by deploy/reproduce.sh),
// each judged across training seeds: a claim is a conjunction of comparisons between two methods
// on one figure, and each comparison is a Welch t-test read against a practical margin.
//
// Three verdicts that cannot be confused. Reading a comparison of a against b (d = mean(a) -
// mean(b), [lo, hi] its 95% interval, m >= 0 the margin below which a difference does not matter):
//   confirmed       the interval says what the claim says;
//   contradicted    the interval says the opposite, significantly;
//   not reproduced  neither: inside the noise (the interval holds both readings) or inside the
//                   margin (the claimed difference is excluded, but so is its opposite).
//   relation    confirmed              contradicted           not reproduced, inside the margin
//   above       lo > 0                 hi < 0                 hi < m
//   below       hi < 0                 lo > 0                 lo > -m
//   not above   hi < m (and not lo>0)  lo > 0                 -
//   not below   lo > -m (and not hi<0) hi < 0                 -
//   same as     -m < lo and hi < m     lo > m or hi < -m      -
//   far below   hi < -m                lo > 0                 lo > -m  (m is then the "far" amount)
//   zero        every value of a is 0  any is not             -        (no test: a count)
// The rest is not reproduced inside the noise, and so is a comparison without a variance to test
// (one seed). A claim is contradicted if any part is; otherwise "not tested" if a method it needs
// was not measured, not reproduced if any part is, and confirmed if every part is.
#pragma once

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "eval/stats.h"

namespace uavmec::eval {

// method -> figure -> one value per training seed (a learned method), or a single value (Random
// and the Expert: they do not learn, so they are one deterministic evaluation on the same tasks).
using Measurements = std::map<std::string, std::map<std::string, std::vector<double>>>;

enum class Relation { kAbove, kBelow, kNotAbove, kNotBelow, kSameAs, kFarBelow, kZero };
enum class Verdict { kConfirmed, kContradicted, kNotReproduced, kNotRun };

struct Comparison {
  std::string a, metric, b;  // b is empty for kZero
  Relation relation = Relation::kAbove;
  // The margin m: margin_abs + margin_rel * |mean(b)|.
  double margin_abs = 0, margin_rel = 0;
};

struct PartResult {
  Comparison cmp;
  Verdict verdict = Verdict::kNotRun;
  std::vector<std::string> missing;  // methods of cmp that were not measured
  std::vector<double> a_values, b_values;
  WelchResult test;
  double margin = 0;  // m, absolute
  // Not reproduced inside the margin (true) rather than inside the noise.
  bool inside_margin = false;
};

struct ClaimResult {
  std::string id, statement;
  std::vector<PartResult> parts;
  std::vector<std::string> notes;  // descriptive figures beside the tests
  Verdict verdict = Verdict::kNotReproduced;
  std::vector<std::string> not_run;  // sorted, unique
  // "confirmed", "contradicted", "not reproduced", "not tested: not run (ddpg, maddpg)"; a
  // contradiction that stands on the methods that ran says which were missing: "contradicted
  // (not run: ddpg)".
  std::string VerdictText() const;
};

// The verdict word of a part or claim: "confirmed", "contradicted", "not reproduced", "not run".
const char* VerdictWord(Verdict v);
// `inside_margin`, when given, is set to whether a kNotReproduced is inside the margin.
Verdict Judge(Relation relation, const WelchResult& test, double margin,
              bool* inside_margin = nullptr);
PartResult Compare(const Measurements& m, const Comparison& cmp);
// Combines parts into the claim's verdict and not_run list, as the header describes.
void Combine(ClaimResult* claim);

// Tests are at 95% (WelchTest's default), and so is every interval printed.
struct ClaimOptions {
  double same_rel = 0.01;   // a difference under 1% of the reference's level is negligible
  double far_rel = 0.10;    // "far" / "markedly": more than 10% of the reference's level
  double converge_abs = 0;  // margin on the convergence episode (set to 10% of the budget)
  double jain_abs = 0.02;   // margin on Jain's index
  std::map<std::string, std::vector<std::string>> notes;  // extra notes by claim id
};

// Figure names the claims read (besides MetricNames() of report.h, from the evaluation):
extern const char kTrainFinal[];     // mean training return over the last 10% of the episodes
extern const char kTrainMean[];      // mean training return over the whole run (area / budget)
extern const char kTrainConverge[];  // episodes until the curve first covers 90% of its rise
extern const char kJain[];           // Jain's index of the SDs' offloads, mean over episodes
extern const char kBoundaryExits[];  // slots whose flight ends outside the UAV's own sub-area

std::vector<ClaimResult> JudgePaperClaims(const Measurements& m, const ClaimOptions& o);

// "DPPOIL", "PPO", ... for the known methods; other names upper-cased.
std::string MethodLabel(const std::string& method);
// A figure's human name with its unit, e.g. "total delay T_total (s)".
std::string MetricLabel(const std::string& metric);
// Numbers as the tables print them: 4 significant digits, thousands without a fraction.
std::string FormatNumber(double v);

// The claims table (Markdown): claim, what was measured, the test, the verdict.
std::string ClaimsTable(const std::vector<ClaimResult>& claims);

// Where a comparison's interval would settle as it narrows around the measured difference d: the
// verdict it tends to and how far d lies from the edge the interval must clear (0 for above and
// below, m or -m for the margins). kNotReproduced (distance NaN) when it tends to neither, i.e.
// to inside the margin: "far below" with -m < d <= 0, "above" with d = 0.
struct Decision {
  Verdict towards = Verdict::kNotReproduced;
  double distance = NAN;
};
Decision DecisionAt(Relation relation, double d, double m);

// Every comparison of two learned methods that is not reproduced inside the noise, with the seeds
// per method its measured difference and spread would need to be decided (SeedsToDecide on
// DecisionAt's distance: at p < 0.05, and at 80% power), as a Markdown table; empty if none.
std::string SeedsToDecideTable(const std::vector<ClaimResult>& claims);

// The readings of the sensitivity table: "far" and "markedly" as `base.far_rel` or read plainly
// (far_rel 0: "far below" is "below"), each under level margins (same_rel) of 0, 0.5% and 1%.
// The convergence and Jain's index margins (absolute) are base's in every reading.
struct Reading {
  std::string label;
  ClaimOptions options;
};
std::vector<Reading> SensitivityReadings(const ClaimOptions& base);
// Every claim's verdict under every reading, in that order: result[reading][claim].
std::vector<std::vector<ClaimResult>> JudgeSensitivity(const Measurements& m,
                                                       const ClaimOptions& base);
// The sensitivity table (Markdown): a row per claim, a column per reading.
std::string SensitivityTable(const Measurements& m, const ClaimOptions& base);

}  // namespace uavmec::eval
