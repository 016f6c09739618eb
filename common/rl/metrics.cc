#include "rl/metrics.h"

#include <sys/stat.h>

#include <algorithm>
#include <stdexcept>

namespace uavmec::rl {
namespace {
constexpr const char* kHeader =
    "update,version,episodes,env_steps,wall_s,episodes_per_s,return,offloads,violations,"
    "F_total,T_total,E_move,E_comp,E_total,policy_loss_flight,policy_loss_alloc,value_loss,"
    "entropy_flight,entropy_alloc,approx_kl_flight,approx_kl_alloc,clip_fraction_flight,"
    "clip_fraction_alloc,explained_variance,grad_norm_flight,grad_norm_alloc,grad_norm_critic,"
    "disc_loss,disc_accuracy,disc_expert_d,disc_agent_d,intrinsic_reward,alpha,drops\n";
}

UpdateStats AverageStats(const std::vector<UpdateStats>& stats) {
  UpdateStats m;
  if (stats.empty()) return m;
  const double k = 1.0 / static_cast<double>(stats.size());
  for (const auto& s : stats) {
    m.policy_loss_flight += k * s.policy_loss_flight;
    m.policy_loss_alloc += k * s.policy_loss_alloc;
    m.value_loss += k * s.value_loss;
    m.entropy_flight += k * s.entropy_flight;
    m.entropy_alloc += k * s.entropy_alloc;
    m.approx_kl_flight += k * s.approx_kl_flight;
    m.approx_kl_alloc += k * s.approx_kl_alloc;
    m.clip_fraction_flight += k * s.clip_fraction_flight;
    m.clip_fraction_alloc += k * s.clip_fraction_alloc;
    m.explained_variance += k * s.explained_variance;
    m.grad_norm_flight += k * s.grad_norm_flight;
    m.grad_norm_alloc += k * s.grad_norm_alloc;
    m.grad_norm_critic += k * s.grad_norm_critic;
    m.disc_loss += k * s.disc_loss;
    m.disc_accuracy += k * s.disc_accuracy;
    m.disc_expert_d += k * s.disc_expert_d;
    m.disc_agent_d += k * s.disc_agent_d;
    m.intrinsic_reward += k * s.intrinsic_reward;
    m.extrinsic_reward += k * s.extrinsic_reward;
    m.alpha = s.alpha;
    m.samples += s.samples;
  }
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
  return m;
}

MetricsWriter::MetricsWriter(const std::string& path, bool append) {
  struct stat st;
  const bool exists = ::stat(path.c_str(), &st) == 0 && st.st_size > 0;
  file_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (!file_) throw std::runtime_error("cannot open metrics file " + path);
  if (!append || !exists) std::fputs(kHeader, file_);
  std::fflush(file_);
}

MetricsWriter::~MetricsWriter() { std::fclose(file_); }

void MetricsWriter::Write(const RoundMetrics& m) {
  const auto& e = m.episode_means;
  const UpdateStats& s = m.mean_stats;
  std::fprintf(file_,
               "%lld,%lld,%lld,%lld,%.3f,%.3f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,"
               "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,"
               "%.6g,%lld\n",
               static_cast<long long>(m.update), static_cast<long long>(m.version),
               static_cast<long long>(m.episodes), static_cast<long long>(m.env_steps), m.wall_s,
               m.episodes_per_s, e[kExtrinsicReturn], e[kOffloads], e[kViolations],
               e[kFairnessTotal], e[kDelayTotal], e[kEnergyMove], e[kEnergyComp],
               e[kEnergyMove] + e[kEnergyComp], s.policy_loss_flight, s.policy_loss_alloc,
               s.value_loss, s.entropy_flight, s.entropy_alloc, s.approx_kl_flight,
               s.approx_kl_alloc, s.clip_fraction_flight, s.clip_fraction_alloc,
               s.explained_variance, s.grad_norm_flight, s.grad_norm_alloc, s.grad_norm_critic,
               s.disc_loss, s.disc_accuracy, s.disc_expert_d, s.disc_agent_d, s.intrinsic_reward,
               s.alpha, static_cast<long long>(m.drops));
  std::fflush(file_);
}

std::string ProgressLine(const RoundMetrics& m, std::int64_t total_episodes) {
  char buf[320];
  const auto& e = m.episode_means;
  std::snprintf(buf, sizeof buf,
                "episodes %lld/%lld  %.1f ep/s  v%lld  return %.1f  offloads %.1f  viol %.1f  "
                "vloss %.3g  kl %.3g/%.3g  ent %.2f/%.2f  D-acc %.2f  alpha %.2f  drops %lld",
                static_cast<long long>(m.episodes), static_cast<long long>(total_episodes),
                m.episodes_per_s, static_cast<long long>(m.version), e[kExtrinsicReturn],
                e[kOffloads], e[kViolations], m.mean_stats.value_loss,
                m.mean_stats.approx_kl_flight, m.mean_stats.approx_kl_alloc,
                m.mean_stats.entropy_flight, m.mean_stats.entropy_alloc, m.mean_stats.disc_accuracy,
                m.mean_stats.alpha, static_cast<long long>(m.drops));
  return buf;
}

}  // namespace uavmec::rl
