#include "learner/floor_report.h"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>

#include "nn/gemm_rate.h"
#include "rl/flop_model.h"

namespace uavmec::learner {
namespace {

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// /proc/cpuinfo's model name: which machine the rate belongs to, for whoever compares runs.
std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) != 0) continue;
    const auto colon = line.find(':');
    if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
  }
  return "unknown";
}

double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + t.tv_nsec * 1e-9;
}

}  // namespace

FloorReport::FloorReport(const config::RunConfig& config, int threads)
    : FloorReport(config, threads, nn::MeasureGemmGflops(kMeasureSeconds)) {}

FloorReport::FloorReport(const config::RunConfig& config, int threads, double gemm_gflops)
    : config_(config),
      layout_(rl::AgentLayout::FromConfig(config)),
      threads_(threads),
      gemm_gflops_(gemm_gflops),
      measured_at_(UtcNow()),
      cpu_start_s_(ProcessCpuSeconds()) {}

void FloorReport::AddRound(const std::vector<rl::UpdateStats>& stats, double update_s,
                           double wall_s) {
  flop_ += rl::RoundFlop(config_, layout_, stats);
  update_s_ += update_s;
  wall_s_ = wall_s;
  cpu_s_ = ProcessCpuSeconds() - cpu_start_s_;
  ++rounds_;
}

double FloorReport::floor_s() const { return flop_ / (gemm_gflops_ * 1e9 * threads_); }

double FloorReport::update_fraction() const {
  return rounds_ > 0 && update_s_ > 0 ? floor_s() / update_s_ : NAN;
}

double FloorReport::wall_fraction() const {
  return rounds_ > 0 && wall_s_ > 0 ? floor_s() / wall_s_ : NAN;
}

double FloorReport::cpu_fraction() const {
  return rounds_ > 0 && cpu_s_ > 0 ? flop_ / (gemm_gflops_ * 1e9) / cpu_s_ : NAN;
}

void FloorReport::AddToSummary(eval::Json* j) const {
  j->Key("floor").BeginObject();
  j->Key("flop").Number(flop_).Key("rounds").Int(rounds_);
  j->Key("gemm_gflops").Number(gemm_gflops_);
  j->Key("gemm_shape").Str("64x64 * 64x120 float, one thread");
  j->Key("gemm_measured_at").Str(measured_at_).Key("cpu").Str(CpuModel());
  j->Key("threads").Int(threads_).Key("floor_s").Number(floor_s());
  j->Key("update_s").Number(update_s_).Key("train_wall_s").Number(wall_s_);
  j->Key("update_fraction").Number(update_fraction());
  j->Key("wall_fraction").Number(wall_fraction());
  j->Key("cpu_s").Number(cpu_s_).Key("cpu_fraction").Number(cpu_fraction());
  j->EndObject();
}

std::string FloorReport::ProgressText() const {
  char buf[200];
  std::snprintf(
      buf, sizeof buf, "  floor %.2f update / %.2f wall / %.2f CPU (%.3g TFLOP, %.1f GFLOP/s x %d)",
      update_fraction(), wall_fraction(), cpu_fraction(), flop_ * 1e-12, gemm_gflops_, threads_);
  return buf;
}

}  // namespace uavmec::learner
