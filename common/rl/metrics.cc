#include "rl/metrics.h"

#include <sys/stat.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace uavmec::rl {
namespace {
constexpr const char* kRunColumns =
    "update,version,episodes,env_steps,wall_s,episodes_per_s,return,offloads,violations,"
    "F_total,T_total,E_move,E_comp,E_total";
}

UpdateStats AverageStats(const std::vector<UpdateStats>& stats) {
  UpdateStats m;
  if (stats.empty()) return m;
  const double k = 1.0 / static_cast<double>(stats.size());
  for (const auto& [name, value] : stats.front().values()) {
    double sum = 0;
    for (const auto& s : stats) sum += k * s.Get(name);
    m.Set(name, sum);
  }
  for (const auto& s : stats) m.samples += s.samples;
  return m;
}

RoundMetrics MakeRoundMetrics(const LearnerCore& core, const std::vector<UpdateStats>& stats,
                              double wall_s, std::int64_t start_episodes) {
  RoundMetrics m;
  m.update = core.updates();
  m.version = core.min_version();
  m.episodes = core.episodes();
  m.env_steps = core.env_steps();
  m.wall_s = wall_s;
  m.episodes_per_s = (core.episodes() - start_episodes) / std::max(wall_s, 1e-9);
  m.episode_means = core.last_episode_means();
  m.mean_stats = AverageStats(stats);
  for (const auto& [cause, n] : core.drops()) m.drops += n;
  m.fallback_slots = core.fallback_slots();
  m.policy_lag_mean = core.last_policy_lag_mean();
  m.policy_lag_max = core.last_policy_lag_max();
  m.update_s = core.last_update_s();
  return m;
}

MetricsWriter::MetricsWriter(const std::string& path, bool append,
                             std::vector<std::string> algorithm_columns)
    : algorithm_columns_(std::move(algorithm_columns)) {
  struct stat st;
  const bool exists = ::stat(path.c_str(), &st) == 0 && st.st_size > 0;
  file_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (!file_) throw std::runtime_error("cannot open metrics file " + path);
  if (!append || !exists) {
    std::fputs(kRunColumns, file_);
    for (const auto& c : algorithm_columns_) std::fprintf(file_, ",%s", c.c_str());
    std::fputs(",drops,fallback_slots,policy_lag_mean,policy_lag_max,update_s\n", file_);
  }
  std::fflush(file_);
}

MetricsWriter::~MetricsWriter() { std::fclose(file_); }

void MetricsWriter::Write(const RoundMetrics& m) {
  const auto& e = m.episode_means;
  std::fprintf(file_, "%lld,%lld,%lld,%lld,%.3f,%.3f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g",
               static_cast<long long>(m.update), static_cast<long long>(m.version),
               static_cast<long long>(m.episodes), static_cast<long long>(m.env_steps), m.wall_s,
               m.episodes_per_s, e[kExtrinsicReturn], e[kOffloads], e[kViolations],
               e[kFairnessTotal], e[kDelayTotal], e[kEnergyMove], e[kEnergyComp],
               e[kEnergyMove] + e[kEnergyComp]);
  for (const auto& c : algorithm_columns_) {
    std::fprintf(file_, ",%.6g", m.mean_stats.Has(c) ? m.mean_stats.Get(c) : 0.0);
  }
  std::fprintf(file_, ",%lld,%lld,%.4g,%lld,%.6f\n", static_cast<long long>(m.drops),
               static_cast<long long>(m.fallback_slots), m.policy_lag_mean,
               static_cast<long long>(m.policy_lag_max), m.update_s);
  std::fflush(file_);
}

std::string ProgressLine(const RoundMetrics& m, std::int64_t total_episodes) {
  char buf[320];
  const auto& e = m.episode_means;
  const UpdateStats& s = m.mean_stats;
  auto figure = [&s](const char* name) { return s.Has(name) ? s.Get(name) : 0.0; };
  int n = std::snprintf(
      buf, sizeof buf,
      "episodes %lld/%lld  %.1f ep/s  v%lld  return %.1f  offloads %.1f  viol %.1f",
      static_cast<long long>(m.episodes), static_cast<long long>(total_episodes), m.episodes_per_s,
      static_cast<long long>(m.version), e[kExtrinsicReturn], e[kOffloads], e[kViolations]);
  auto append = [&](const char* fmt, auto... args) {
    if (n > 0 && n < static_cast<int>(sizeof buf))
      n += std::snprintf(buf + n, sizeof buf - n, fmt, args...);
  };
  if (s.Has("critic_loss")) {
    append("  qloss %.3g  Q %.3g  steps %.0f", figure("critic_loss"), figure("actor_q"),
           figure("gradient_steps"));
  } else {
    append("  vloss %.3g  kl %.3g/%.3g  ent %.2f/%.2f", figure("value_loss"),
           figure("approx_kl_flight"), figure("approx_kl_alloc"), figure("entropy_flight"),
           figure("entropy_alloc"));
  }
  if (s.Has("disc_accuracy") && n > 0 && n < static_cast<int>(sizeof buf)) {
    n += std::snprintf(buf + n, sizeof buf - n, "  D-acc %.2f  alpha %.2f", figure("disc_accuracy"),
                       figure("alpha"));
  }
  if (n > 0 && n < static_cast<int>(sizeof buf)) {
    std::snprintf(buf + n, sizeof buf - n, "  lag %.2f/%lld  drops %lld", m.policy_lag_mean,
                  static_cast<long long>(m.policy_lag_max), static_cast<long long>(m.drops));
  }
  return buf;
}

}  // namespace uavmec::rl
