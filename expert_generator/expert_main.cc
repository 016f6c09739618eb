// uavmec_expert: runs the heuristic Expert on whole in-process worlds and publishes its
// (o, flight, alloc) samples per UAV to the learner until the learner's expert buffer is full.
// Exit codes as uavmec_worker's: 0 done, 2 error, 3 config mismatch, 4 no learner at the start,
// 5 stalled (run.stall_timeout_s). A learner that goes quiet is waited for, saying so.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "base/rng.h"
#include "config/config.h"
#include "process/cli.h"
#include "rl/rollout.h"
#include "sim/layout.h"
#include "transport/convert.h"
#include "transport/run_member.h"

namespace {

using uavmec::process::ExitError;
using uavmec::process::kExitStalled;

struct Options {
  std::string config_path, run;
  int domain = 0;
  int replicas = 0;  // 0: the config's run.replicas
  std::uint64_t seed = 0;
  bool has_seed = false;
  std::int64_t max_samples = 0;  // per uav; 0: until the learner is full
  double learner_timeout_s = 30;
};

// After the learner's buffer worth of samples, how long the learner gets to report full before
// more episodes are sent, and the pace of those.
constexpr auto kRefillWait = std::chrono::seconds(3);
constexpr auto kRefillInterval = std::chrono::milliseconds(200);

// Samples [begin, begin + count) of `all` as one message's worth.
uavmec::rl::ExpertSamples Slice(const uavmec::rl::ExpertSamples& all, int begin, int count) {
  uavmec::rl::ExpertSamples s;
  s.uav = all.uav;
  s.count = count;
  s.obs_dim = all.obs_dim;
  s.flight_dim = all.flight_dim;
  s.alloc_dim = all.alloc_dim;
  s.obs.assign(all.obs.begin() + static_cast<size_t>(begin) * all.obs_dim,
               all.obs.begin() + static_cast<size_t>(begin + count) * all.obs_dim);
  s.flight.assign(all.flight.begin() + static_cast<size_t>(begin) * all.flight_dim,
                  all.flight.begin() + static_cast<size_t>(begin + count) * all.flight_dim);
  s.alloc.assign(all.alloc.begin() + static_cast<size_t>(begin) * all.alloc_dim,
                 all.alloc.begin() + static_cast<size_t>(begin + count) * all.alloc_dim);
  return s;
}

int RunExpert(const Options& o) {
  namespace config = uavmec::config;
  namespace transport = uavmec::transport;
  config::RunConfig cfg = config::LoadConfigFile(o.config_path);
  if (o.has_seed) cfg.mutable_run()->set_seed(o.seed);
  cfg.mutable_run()->set_name(o.run);
  config::ValidateConfig(cfg);
  transport::RunSession session(o.run, o.domain);
  spdlog::info("uavmec_expert: run '{}' domain {}", o.run, o.domain);
  // The learner's E, groups and sync mode and lag: the expert's episodes do not depend on them (a
  // batch size only groups the same episodes), so they are not this process's to disagree with.
  auto with_learners_choices = [&cfg](const uavmec_RunInfo& info) {
    config::RunConfig c = transport::WithLearnersChoices(cfg, info);
    c.mutable_run()->set_replicas(static_cast<int>(info.replicas));
    return c;
  };
  const auto info = uavmec::transport::WaitForRunInfo(
      session, o.run, o.domain, o.learner_timeout_s, [&](const uavmec_RunInfo& i) {
        return transport::ConfigMismatch(with_learners_choices(i), i);
      });
  cfg = with_learners_choices(*info);
  // The buffer size is the learner's (gail is not part of the rollout config hash).
  const config::RunConfig learners = transport::LearnerConfig(*info);
  const double stall_s = learners.run().stall_timeout_s();
  const std::int64_t buffer_episodes = learners.gail().expert_buffer_episodes();
  const int batch = o.replicas > 0 ? o.replicas : static_cast<int>(info->replicas);

  const uavmec::sim::SimParams params = config::ToSimParams(cfg);
  const uavmec::sim::Layout layout = uavmec::sim::Layout::Generate(params);
  const std::uint64_t seed = uavmec::HashSeed({cfg.run().seed(), 0xe4e7u});
  transport::Writer<uavmec_ExpertSamples> writer(session.publisher());
  uavmec::transport::LearnerWatch watch(session);
  watch.Follow(info->incarnation);
  // Says every kWaitReportS what it waits for; gives up after run.stall_timeout_s if that is set.
  auto report_wait = [&, next_log = std::chrono::steady_clock::now()](
                         std::chrono::steady_clock::time_point since,
                         const std::string& what) mutable {
    uavmec::process::ThrowIfStopped();
    const auto now = std::chrono::steady_clock::now();
    const double waited = std::chrono::duration<double>(now - since).count();
    if (waited >= uavmec::transport::kWaitReportS && now >= next_log) {
      spdlog::info("uavmec_expert: waiting {:.0f} s for {} (learner last heard {:.0f} s ago)",
                   waited, what, watch.SilentFor());
      next_log = now + std::chrono::seconds(static_cast<int>(uavmec::transport::kWaitReportS));
    }
    if (stall_s > 0 && waited >= stall_s) {
      throw ExitError(kExitStalled, "stalled: waited " + std::to_string(static_cast<int>(waited)) +
                                        " s (run.stall_timeout_s) for " + what);
    }
  };
  // Samples written before the learner's reader matched would be lost (volatile topic).
  const auto match_since = std::chrono::steady_clock::now();
  while (!writer.WaitForMatch(DDS_MSECS(100))) {
    watch.Poll();
    report_wait(match_since, "the learner's ExpertSamples reader to match");
  }

  const int n = params.num_uavs;
  std::vector<std::uint32_t> seq(n, 0);
  std::vector<std::int64_t> published(n, 0);
  auto check_learner = [&](std::chrono::steady_clock::time_point since) {
    report_wait(since, "the learner to fill its expert buffer");
  };
  // True once the learner is full or every uav has its --max-samples.
  auto done = [&] {
    watch.Poll();
    if (watch.expert_full()) return true;
    if (o.max_samples <= 0) return false;
    return std::all_of(published.begin(), published.end(),
                       [&](std::int64_t p) { return p >= o.max_samples; });
  };
  // Uav by uav, in messages of at most kMaxSteps samples: the order in which the in-process
  // driver fills the buffers.
  auto publish = [&](const std::vector<uavmec::rl::ExpertSamples>& samples) {
    for (int u = 0; u < n; ++u) {
      const auto& all = samples[u];
      for (int begin = 0; begin < all.count;) {
        std::int64_t count = std::min<std::int64_t>(all.count - begin, uavmec_kMaxSteps);
        if (o.max_samples > 0) count = std::min(count, o.max_samples - published[u]);
        if (count <= 0) break;
        const auto slice = Slice(all, begin, static_cast<int>(count));
        uavmec_ExpertSamples s;
        transport::BindExpertSamples(slice, seq[u], &s);
        // Keep-all with limits: a full learner reader blocks the write (back-pressure); retry
        // until it drains, unless the learner is full or gone meanwhile.
        const auto since = std::chrono::steady_clock::now();
        while (!writer.TryWrite(s)) {
          if (done()) return;
          check_learner(since);
        }
        ++seq[u];
        published[u] += count;
        begin += static_cast<int>(count);
      }
    }
  };

  // Exactly the learner's buffer first, episodes 0..B-1 as --inprocess uses: a ring that keeps the
  // newest samples would otherwise hold whatever arrived last, and a sync run would not repeat.
  publish(uavmec::rl::CollectExpertSamples(params, layout, batch, seed, 0, buffer_episodes));
  std::int64_t episode = buffer_episodes;
  // More only if the learner is still not full (it dropped samples, or restarted empty).
  auto next_refill = std::chrono::steady_clock::now() + kRefillWait;
  const auto refill_since = std::chrono::steady_clock::now();
  while (!done()) {
    check_learner(refill_since);
    if (std::chrono::steady_clock::now() >= next_refill) {
      publish(uavmec::rl::CollectExpertSamples(params, layout, batch, seed, episode, batch));
      episode += batch;
      next_refill = std::chrono::steady_clock::now() + kRefillInterval;
    }
    dds_sleepfor(DDS_MSECS(20));
  }
  spdlog::info(
      "uavmec_expert: done after {} episodes ({} messages to uav 0): {}", episode, seq[0],
      watch.expert_full() ? "the learner's expert buffer is full" : "--max-samples reached");
  return 0;
}

int Run(int argc, char** argv) {
  CLI::App app{"uavmec_expert: publishes the heuristic Expert's samples to the uavmec learner"};
  Options o;
  app.add_option("--config", o.config_path, "Run config (protobuf text format), as the learner's")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--run", o.run, "Run name (the DDS partition)")->required();
  app.add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
  app.add_option("--seed", o.seed, "Run seed (overrides run.seed)");
  app.add_option("--replicas", o.replicas,
                 "Episodes per Expert batch (default: the learner's run.replicas)")
      ->check(CLI::Range(1, 64));
  app.add_option("--max-samples", o.max_samples,
                 "Stop after this many samples per UAV (0: when the learner is full)")
      ->check(CLI::Range(0, 1000000000))
      ->capture_default_str();
  app.add_option("--learner-timeout", o.learner_timeout_s,
                 "Seconds to wait for the run's RunInfo at the start before exiting with 4 (once "
                 "joined, a quiet learner is waited for: see run.stall_timeout_s)")
      ->check(CLI::Range(0.001, 86400.0))
      ->capture_default_str();
  std::string log_level = "info";
  uavmec::process::AddLogLevelOption(app, &log_level);
  if (const auto code = uavmec::process::ParseCommandLine(app, argc, argv)) return *code;
  uavmec::process::SetLogLevel(log_level);
  o.has_seed = app.count("--seed") > 0;
  return RunExpert(o);
}

}  // namespace

int main(int argc, char** argv) {
  return uavmec::process::ProcessMain("uavmec_expert", argc, argv, Run);
}
