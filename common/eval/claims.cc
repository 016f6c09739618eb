#include "eval/claims.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <set>

#include "eval/report.h"
#include "eval/stats.h"

namespace uavmec::eval {

const char kTrainFinal[] = "train_final";
const char kTrainMean[] = "train_mean";
const char kTrainConverge[] = "train_converge";
const char kJain[] = "jain";
const char kBoundaryExits[] = "boundary_exits";

namespace {

const char* RelationWords(Relation r) {
  switch (r) {
    case Relation::kAbove:
      return "above";
    case Relation::kBelow:
      return "below";
    case Relation::kNotAbove:
      return "not above";
    case Relation::kNotBelow:
      return "not below";
    case Relation::kSameAs:
      return "same as";
    case Relation::kFarBelow:
      return "far below";
    case Relation::kZero:
      return "zero";
  }
  return "?";
}

std::string Join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

// Mean [95% t-interval across seeds]; a baseline's single evaluation as it is.
std::string Interval(const std::vector<double>& v) {
  if (v.size() == 1) return FormatNumber(v[0]) + " (one evaluation)";
  const Summary s = Summarize(v);
  return FormatNumber(s.mean) + " [" + FormatNumber(s.ci_low) + ", " + FormatNumber(s.ci_high) +
         "]";
}

std::string FormatP(double p) {
  char buf[32];
  if (p < 1e-4) return "p < 1e-4";
  std::snprintf(buf, sizeof buf, "p = %.2g", p);
  return buf;
}

// Why a part is not reproduced, after its verdict word.
const char* Why(const PartResult& p) {
  if (p.verdict != Verdict::kNotReproduced) return "";
  return p.inside_margin ? " (inside the margin)" : " (inside the noise)";
}

Comparison Cmp(const std::string& a, const char* metric, Relation r, const std::string& b,
               double rel, double abs = 0) {
  Comparison c;
  c.a = a;
  c.metric = metric;
  c.b = b;
  c.relation = r;
  c.margin_rel = rel;
  c.margin_abs = abs;
  return c;
}

}  // namespace

const char* VerdictWord(Verdict v) {
  switch (v) {
    case Verdict::kConfirmed:
      return "confirmed";
    case Verdict::kContradicted:
      return "contradicted";
    case Verdict::kNotReproduced:
      return "not reproduced";
    case Verdict::kNotRun:
      return "not run";
  }
  return "?";
}

std::string MethodLabel(const std::string& method) {
  static const std::map<std::string, std::string> kLabels = {
      {"dppoil", "DPPOIL"}, {"ppo", "PPO"},       {"mappo", "MAPPO"},  {"ddpg", "DDPG"},
      {"maddpg", "MADDPG"}, {"random", "Random"}, {"expert", "Expert"}};
  const auto it = kLabels.find(method);
  if (it != kLabels.end()) return it->second;
  std::string out = method;
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

std::string MetricLabel(const std::string& metric) {
  static const std::map<std::string, std::string> kLabels = {
      {"offloads", "offloads per episode"},
      {"violations", "deadline violations per episode"},
      {"F_total", "fairness F_total"},
      {"T_total", "total delay T_total (s)"},
      {"avg_delay", "average delay (s)"},
      {"E_total", "energy E_total (J)"},
      {"E_move", "propulsion energy E_move (J)"},
      {"E_comp", "compute energy E_comp (J)"},
      {"extrinsic_return", "evaluation return"},
      {kTrainFinal, "final training return (last 10% of episodes)"},
      {kTrainMean, "mean training return over the run"},
      {kTrainConverge, "episodes to 90% of the curve's rise"},
      {kJain, "Jain's index of SD offloads"},
      {kBoundaryExits, "slots ending outside the own sub-area"}};
  const auto it = kLabels.find(metric);
  return it == kLabels.end() ? metric : it->second;
}

std::string FormatNumber(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "n/a" : (v > 0 ? "inf" : "-inf");
  char buf[48];
  const double a = std::abs(v);
  if (a >= 1e3 && a < 1e9) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    // Thousands separators, as docs/learning.md prints its tables.
    std::string s = buf, out;
    const std::size_t start = s[0] == '-' ? 1 : 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (i > start && (s.size() - i) % 3 == 0) out += ',';
      out += s[i];
    }
    return out;
  }
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

Verdict Judge(Relation relation, const WelchResult& t, double m, bool* inside_margin) {
  bool margin = false;
  const Verdict v = [&] {
    if (!t.valid || !std::isfinite(t.ci_low) || !std::isfinite(t.ci_high)) {
      return Verdict::kNotReproduced;
    }
    const double lo = t.ci_low, hi = t.ci_high;
    switch (relation) {
      case Relation::kAbove:
        if (lo > 0) return Verdict::kConfirmed;
        if (hi < 0) return Verdict::kContradicted;
        margin = hi < m;
        return Verdict::kNotReproduced;
      case Relation::kBelow:
        if (hi < 0) return Verdict::kConfirmed;
        if (lo > 0) return Verdict::kContradicted;
        margin = lo > -m;
        return Verdict::kNotReproduced;
      case Relation::kNotAbove:
        if (lo > 0) return Verdict::kContradicted;
        if (hi < m) return Verdict::kConfirmed;
        return Verdict::kNotReproduced;
      case Relation::kNotBelow:
        if (hi < 0) return Verdict::kContradicted;
        if (lo > -m) return Verdict::kConfirmed;
        return Verdict::kNotReproduced;
      case Relation::kSameAs:
        if (lo > -m && hi < m) return Verdict::kConfirmed;
        if (lo > m || hi < -m) return Verdict::kContradicted;
        return Verdict::kNotReproduced;
      case Relation::kFarBelow:
        if (hi < -m) return Verdict::kConfirmed;
        if (lo > 0) return Verdict::kContradicted;
        margin = lo > -m;
        return Verdict::kNotReproduced;
      case Relation::kZero:
        break;
    }
    return Verdict::kNotReproduced;
  }();
  if (inside_margin) *inside_margin = margin;
  return v;
}

PartResult Compare(const Measurements& m, const Comparison& cmp) {
  PartResult r;
  r.cmp = cmp;
  auto values = [&](const std::string& method, std::vector<double>* out) {
    const auto it = m.find(method);
    if (it != m.end()) {
      const auto jt = it->second.find(cmp.metric);
      if (jt != it->second.end() && !jt->second.empty()) {
        *out = jt->second;
        return;
      }
    }
    r.missing.push_back(method);
  };
  values(cmp.a, &r.a_values);
  if (cmp.relation == Relation::kZero) {
    if (!r.missing.empty()) return r;
    const bool all_zero =
        std::all_of(r.a_values.begin(), r.a_values.end(), [](double v) { return v == 0; });
    r.verdict = all_zero ? Verdict::kConfirmed : Verdict::kContradicted;
    return r;
  }
  values(cmp.b, &r.b_values);
  if (!r.missing.empty()) return r;
  r.test = WelchTest(r.a_values, r.b_values);
  r.margin = cmp.margin_abs + cmp.margin_rel * std::abs(r.test.mean_b);
  r.verdict = Judge(cmp.relation, r.test, r.margin, &r.inside_margin);
  return r;
}

void Combine(ClaimResult* c) {
  std::set<std::string> not_run;
  bool contradicted = false, not_reproduced = false;
  for (const auto& p : c->parts) {
    for (const auto& m : p.missing) not_run.insert(m);
    contradicted |= p.verdict == Verdict::kContradicted;
    not_reproduced |= p.verdict == Verdict::kNotReproduced;
  }
  c->not_run.assign(not_run.begin(), not_run.end());
  if (contradicted) {
    c->verdict = Verdict::kContradicted;
  } else if (!not_run.empty()) {
    c->verdict = Verdict::kNotRun;
  } else if (not_reproduced || c->parts.empty()) {
    c->verdict = Verdict::kNotReproduced;
  } else {
    c->verdict = Verdict::kConfirmed;
  }
}

std::string ClaimResult::VerdictText() const {
  const std::string missing = Join(not_run, ", ");
  switch (verdict) {
    case Verdict::kNotRun:
      return "not tested: not run (" + missing + ")";
    case Verdict::kContradicted:
      return missing.empty() ? "contradicted" : "contradicted (not run: " + missing + ")";
    default:
      return VerdictWord(verdict);
  }
}

std::vector<ClaimResult> JudgePaperClaims(const Measurements& m, const ClaimOptions& o) {
  using R = Relation;
  const std::vector<std::string> ppo_family = {"dppoil", "ppo", "mappo"};
  const std::vector<std::string> ddpg_family = {"ddpg", "maddpg"};
  std::vector<ClaimResult> claims;
  auto claim = [&](const char* id, const char* statement, std::vector<Comparison> parts) {
    ClaimResult c;
    c.id = id;
    c.statement = statement;
    for (const auto& p : parts) c.parts.push_back(Compare(m, p));
    const auto it = o.notes.find(id);
    if (it != o.notes.end()) c.notes = it->second;
    Combine(&c);
    claims.push_back(std::move(c));
  };
  // A note on the last claim: `metric` of each of `who` that was measured.
  auto note_each = [&](const char* metric, const std::vector<std::string>& who) {
    std::vector<std::string> parts;
    for (const auto& w : who) {
      const auto it = m.find(w);
      if (it == m.end() || !it->second.count(metric)) continue;
      parts.push_back(MethodLabel(w) + " " + Interval(it->second.at(metric)));
    }
    if (!parts.empty()) {
      claims.back().notes.push_back(MetricLabel(metric) + ": " + Join(parts, ", "));
    }
  };

  std::vector<Comparison> c1 = {
      Cmp("dppoil", kTrainConverge, R::kSameAs, "ppo", 0, o.converge_abs),
      Cmp("dppoil", kTrainConverge, R::kSameAs, "mappo", 0, o.converge_abs),
      Cmp("ppo", kTrainConverge, R::kSameAs, "mappo", 0, o.converge_abs)};
  for (const auto& d : ddpg_family) {
    // "Converges far better": the whole curve, speed and level together, i.e. its mean level.
    for (const auto& p : ppo_family) c1.push_back(Cmp(d, kTrainMean, R::kFarBelow, p, o.far_rel));
  }
  claim("C1",
        "DPPOIL, PPO and MAPPO converge at the same speed (from about 1,500 of the paper's "
        "episodes), far better than DDPG and MADDPG",
        c1);
  note_each(kTrainConverge, {"dppoil", "ppo", "mappo", "ddpg", "maddpg"});

  std::vector<Comparison> c2 = {Cmp("dppoil", kTrainMean, R::kAbove, "ppo", o.same_rel)};
  for (const char* other : {"ppo", "mappo", "ddpg", "maddpg", "random"}) {
    c2.push_back(Cmp("dppoil", kTrainFinal, R::kAbove, other, o.same_rel));
  }
  claim("C2", "DPPOIL's learning curve is always above PPO's, and its final level is the highest",
        c2);

  claim("C3", "MAPPO is not better than PPO",
        {Cmp("mappo", kTrainFinal, R::kNotAbove, "ppo", o.same_rel)});

  claim("C4", "MADDPG is worse than DDPG; DDPG and MADDPG are markedly bad",
        {Cmp("maddpg", kTrainFinal, R::kBelow, "ddpg", o.same_rel),
         Cmp("ddpg", "extrinsic_return", R::kFarBelow, "ppo", o.far_rel),
         Cmp("maddpg", "extrinsic_return", R::kFarBelow, "ppo", o.far_rel)});

  std::vector<Comparison> c5;
  for (const char* other : {"ppo", "mappo", "ddpg", "maddpg", "random"}) {
    c5.push_back(Cmp("dppoil", "offloads", R::kAbove, other, o.same_rel));
  }
  claim("C5", "DPPOIL offloads the most tasks of all methods", c5);
  note_each("offloads", {"expert"});

  claim("C6", "DPPOIL's total delay is larger than PPO's but its average delay is lower",
        {Cmp("dppoil", "T_total", R::kAbove, "ppo", o.same_rel),
         Cmp("dppoil", "avg_delay", R::kBelow, "ppo", o.same_rel)});

  claim("C7", "PPO consumes less energy than DPPOIL (and offloads fewer tasks)",
        {Cmp("ppo", "E_total", R::kBelow, "dppoil", o.same_rel),
         Cmp("ppo", "offloads", R::kBelow, "dppoil", o.same_rel)});

  claim("C8",
        "The multi-agent variants (MAPPO, MADDPG) execute the mission worse than their "
        "single-agent counterparts",
        {Cmp("mappo", "extrinsic_return", R::kBelow, "ppo", o.same_rel),
         Cmp("maddpg", "extrinsic_return", R::kBelow, "ddpg", o.same_rel)});

  claim("C9", "DPPOIL's UAVs do not fly into other UAVs' sub-areas and keep the SDs' service fair",
        {Cmp("dppoil", kBoundaryExits, R::kZero, "", 0),
         Cmp("dppoil", kJain, R::kNotBelow, "ppo", 0, o.jain_abs),
         Cmp("dppoil", kJain, R::kNotBelow, "random", 0, o.jain_abs),
         // The paper's own fairness: F_total, the sum of f_{m,t} over the served SDs.
         Cmp("dppoil", "F_total", R::kNotBelow, "ppo", o.same_rel),
         Cmp("dppoil", "F_total", R::kNotBelow, "random", o.same_rel)});
  note_each(kJain, {"dppoil", "ppo", "mappo", "ddpg", "maddpg", "random", "expert"});
  return claims;
}

std::string ClaimsTable(const std::vector<ClaimResult>& claims) {
  std::string out = "| | claim | measured | test across seeds | verdict |\n|---|---|---|---|---|\n";
  char buf[256];
  for (const auto& c : claims) {
    std::vector<std::string> measured, tests;
    int untestable = 0;
    for (const auto& p : c.parts) {
      const std::string a = MethodLabel(p.cmp.a);
      const std::string head = a + " " + RelationWords(p.cmp.relation) +
                               (p.cmp.b.empty() ? "" : " " + MethodLabel(p.cmp.b)) + ", " +
                               MetricLabel(p.cmp.metric);
      if (!p.missing.empty()) {
        ++untestable;
        continue;
      }
      if (p.cmp.relation == Relation::kZero) {
        double total = 0;
        for (double v : p.a_values) total += v;
        std::snprintf(buf, sizeof buf, ": %s in all (%zu seeds)", FormatNumber(total).c_str(),
                      p.a_values.size());
        measured.push_back(head + buf);
        tests.push_back(std::string("a count, no test: ") + VerdictWord(p.verdict));
        continue;
      }
      measured.push_back(head + ": " + Interval(p.a_values) + " vs " + Interval(p.b_values));
      const WelchResult& t = p.test;
      if (!t.valid) {
        tests.push_back("one value per side, no test: " + std::string(VerdictWord(p.verdict)));
        continue;
      }
      std::snprintf(buf, sizeof buf, "d = %s [%s, %s], t(%.3g) = %.3g, %s, m = %s: %s%s",
                    FormatNumber(t.diff).c_str(), FormatNumber(t.ci_low).c_str(),
                    FormatNumber(t.ci_high).c_str(), t.df, t.t, FormatP(t.p).c_str(),
                    FormatNumber(p.margin).c_str(), VerdictWord(p.verdict), Why(p));
      tests.push_back(buf);
    }
    if (untestable > 0) {
      std::vector<std::string> labels;
      for (const auto& w : c.not_run) labels.push_back(MethodLabel(w));
      std::snprintf(buf, sizeof buf, "%d of %zu comparisons need %s: not run", untestable,
                    c.parts.size(), Join(labels, ", ").c_str());
      measured.push_back(buf);
      tests.push_back("not run");
    }
    for (const auto& n : c.notes) measured.push_back("(" + n + ")");
    out += "| " + c.id + " | " + c.statement + " | " + Join(measured, "<br>") + " | " +
           Join(tests, "<br>") + " | **" + c.VerdictText() + "** |\n";
  }
  return out;
}

Decision DecisionAt(Relation relation, double d, double m) {
  Decision out;
  auto to = [&](Verdict v, double distance) {
    if (distance > 0) out = {v, distance};
    return out;
  };
  switch (relation) {
    case Relation::kAbove:
      return d > 0 ? to(Verdict::kConfirmed, d) : to(Verdict::kContradicted, -d);
    case Relation::kBelow:
      return d < 0 ? to(Verdict::kConfirmed, -d) : to(Verdict::kContradicted, d);
    case Relation::kNotAbove:  // significantly above contradicts first, however little
      return d > 0 ? to(Verdict::kContradicted, d) : to(Verdict::kConfirmed, m - d);
    case Relation::kNotBelow:
      return d < 0 ? to(Verdict::kContradicted, -d) : to(Verdict::kConfirmed, d + m);
    case Relation::kSameAs:
      return std::abs(d) < m ? to(Verdict::kConfirmed, m - std::abs(d))
                             : to(Verdict::kContradicted, std::abs(d) - m);
    case Relation::kFarBelow:
      if (d < -m) return to(Verdict::kConfirmed, -m - d);
      return d > 0 ? to(Verdict::kContradicted, d) : out;
    case Relation::kZero:
      break;
  }
  return out;
}

std::string SeedsToDecideTable(const std::vector<ClaimResult>& claims) {
  std::string rows;
  auto seeds = [](int n) { return n < 0 ? std::string("-") : FormatNumber(n); };
  for (const auto& c : claims) {
    for (const auto& p : c.parts) {
      if (p.verdict != Verdict::kNotReproduced || p.inside_margin || p.a_values.size() < 2 ||
          p.b_values.size() < 2 || !p.test.valid) {
        continue;
      }
      const Summary a = Summarize(p.a_values), b = Summarize(p.b_values);
      const Decision at = DecisionAt(p.cmp.relation, p.test.diff, p.margin);
      const bool decides = at.towards != Verdict::kNotReproduced;
      rows += "| " + c.id + " | " + MethodLabel(p.cmp.a) + " " + RelationWords(p.cmp.relation) +
              " " + MethodLabel(p.cmp.b) + ", " + MetricLabel(p.cmp.metric) + " | " +
              FormatNumber(p.test.diff) + " | " + FormatNumber(p.margin) + " | " +
              FormatNumber(a.std) + ", " + FormatNumber(b.std) + " | " +
              std::to_string(p.a_values.size()) + ", " + std::to_string(p.b_values.size()) + " | " +
              (decides ? VerdictWord(at.towards) : "inside the margin") + " | " +
              seeds(decides ? SeedsToDecide(at.distance, a.std, b.std, 0.5) : -1) + " | " +
              seeds(decides ? SeedsToDecide(at.distance, a.std, b.std, 0.8) : -1) + " |\n";
    }
  }
  if (rows.empty()) return "";
  return "| claim | comparison | d | m | sd across seeds (first, second) | seeds now | tends to | "
         "seeds for p < 0.05 | seeds for 80% power |\n|---|---|---|---|---|---|---|---|---|\n" +
         rows;
}

std::vector<Reading> SensitivityReadings(const ClaimOptions& base) {
  std::vector<Reading> readings;
  char label[96];
  for (const bool plain : {false, true}) {
    for (const double margin : {0.0, 0.005, 0.01}) {
      Reading r;
      r.options = base;
      r.options.same_rel = margin;
      if (plain) r.options.far_rel = 0;
      if (plain) {
        std::snprintf(label, sizeof label, "plain, m = %g%%", 100 * margin);
      } else {
        std::snprintf(label, sizeof label, "far = %g%%, m = %g%%", 100 * base.far_rel,
                      100 * margin);
      }
      r.label = label;
      readings.push_back(std::move(r));
    }
  }
  return readings;
}

std::vector<std::vector<ClaimResult>> JudgeSensitivity(const Measurements& m,
                                                       const ClaimOptions& base) {
  std::vector<std::vector<ClaimResult>> out;
  for (const auto& r : SensitivityReadings(base)) out.push_back(JudgePaperClaims(m, r.options));
  return out;
}

std::string SensitivityTable(const Measurements& m, const ClaimOptions& base) {
  const auto readings = SensitivityReadings(base);
  const auto judged = JudgeSensitivity(m, base);
  std::string out = "| claim |";
  for (const auto& r : readings) out += " " + r.label + " |";
  out += "\n|---|";
  for (std::size_t k = 0; k < readings.size(); ++k) out += "---|";
  out += "\n";
  for (std::size_t c = 0; c < judged.front().size(); ++c) {
    out += "| " + judged.front()[c].id + " |";
    for (const auto& claims : judged) out += " " + claims[c].VerdictText() + " |";
    out += "\n";
  }
  return out;
}

}  // namespace uavmec::eval
