#include "eval/report.h"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "eval/json.h"

namespace uavmec::eval {
namespace {

// Per-episode values of a metric for one UAV, or for the sum over UAVs when uav < 0.
std::vector<double> Series(const EvalResult& result, int uav, const std::string& name) {
  std::vector<double> out;
  out.reserve(result.episodes.size());
  for (const auto& per_uav : result.episodes) {
    sim::EpisodeStats s;
    if (uav >= 0) {
      s = per_uav[uav];
    } else {
      for (const auto& u : per_uav) s += u;
    }
    out.push_back(MetricValue(s, name));
  }
  return out;
}

void WriteSummaries(Json& j, const EvalResult& result, int uav) {
  j.BeginObject();
  for (const auto& name : MetricNames()) {
    const Summary s = Summarize(Series(result, uav, name));
    j.Key(name.c_str()).BeginObject().Key("mean").Number(s.mean).Key("std").Number(s.std);
    j.Key("ci95").BeginArray().Number(s.ci_low).Number(s.ci_high).EndArray().EndObject();
  }
  j.EndObject();
}

}  // namespace

Summary Summarize(const std::vector<double>& v) {
  Summary s;
  const double n = static_cast<double>(v.size());
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= n;
  if (v.size() < 2) {
    s.ci_low = s.ci_high = s.mean;
    return s;
  }
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(ss / (n - 1));
  const boost::math::students_t dist(n - 1);
  const double half = boost::math::quantile(dist, 0.975) * s.std / std::sqrt(n);
  s.ci_low = s.mean - half;
  s.ci_high = s.mean + half;
  return s;
}

const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> kNames = {"offloads", "violations", "F_total",
                                                  "T_total",  "avg_delay",  "E_total",
                                                  "E_move",   "E_comp",     "extrinsic_return"};
  return kNames;
}

double MetricValue(const sim::EpisodeStats& s, const std::string& name) {
  if (name == "offloads") return s.offloads;
  if (name == "violations") return s.violations;
  if (name == "F_total") return s.fairness_total;
  if (name == "T_total") return s.delay_total;
  if (name == "avg_delay") return s.AverageDelay();
  if (name == "E_total") return s.EnergyTotal();
  if (name == "E_move") return s.e_move;
  if (name == "E_comp") return s.e_comp;
  if (name == "extrinsic_return") return s.extrinsic_return;
  throw std::invalid_argument("unknown metric " + name);
}

std::string ReportJson(const EvalResult& result, const ReportMeta& meta) {
  Json j;
  j.BeginObject().Key("policy").Str(meta.policy);
  if (!meta.checkpoint.empty()) j.Key("checkpoint").Str(meta.checkpoint);
  j.Key("seed").Int(static_cast<long long>(meta.seed));
  char hash[24];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(meta.config_hash));
  j.Key("config_hash").Str(hash);
  if (!meta.contested.empty()) j.Key("contested").Str(meta.contested);
  j.Key("episodes").Int(static_cast<long long>(result.episodes.size()));
  j.Key("total");
  WriteSummaries(j, result, -1);
  j.Key("per_uav").BeginArray();
  for (int u = 0; u < result.num_uavs; ++u) WriteSummaries(j, result, u);
  j.EndArray().EndObject();
  return j.str() + "\n";
}

std::string ReportTable(const EvalResult& result, const ReportMeta& meta) {
  std::string out;
  char buf[256];
  std::snprintf(
      buf, sizeof buf, "policy %s, %zu episodes, seed %llu (mean +- 95%% CI half-width)\n",
      meta.policy.c_str(), result.episodes.size(), static_cast<unsigned long long>(meta.seed));
  out += buf;
  if (!meta.contested.empty()) {
    out += "CONTESTED: " + meta.contested +
           " had two writers at once while this policy was trained (run.on_contested FLAG): the "
           "result may rest on a stranger's samples; see its learner_summary.json\n";
  }
  std::snprintf(buf, sizeof buf, "%-17s", "metric");
  out += buf;
  for (int u = 0; u < result.num_uavs; ++u) {
    std::snprintf(buf, sizeof buf, " %21s", ("uav " + std::to_string(u)).c_str());
    out += buf;
  }
  std::snprintf(buf, sizeof buf, " %21s\n", "total");
  out += buf;
  for (const auto& name : MetricNames()) {
    std::snprintf(buf, sizeof buf, "%-17s", name.c_str());
    out += buf;
    for (int u = 0; u <= result.num_uavs; ++u) {
      const int which = u < result.num_uavs ? u : -1;
      const Summary s = Summarize(Series(result, which, name));
      std::snprintf(buf, sizeof buf, " %11.4g +- %-7.3g", s.mean, s.mean - s.ci_low);
      out += buf;
    }
    out += '\n';
  }
  return out;
}

}  // namespace uavmec::eval
