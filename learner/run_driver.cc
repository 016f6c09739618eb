#include "learner/run_driver.h"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

#include "base/clock.h"
#include "process/process.h"
#include "process/wait_policy.h"
#include "rl/checkpoint_io.h"

namespace uavmec::learner {
namespace {

// How often the progress line is printed while the run goes on (and always at its end).
constexpr double kProgressEveryS = 1;

// Information for the operator; --quiet keeps only warnings and errors.
template <typename... A>
void Log(bool quiet, fmt::format_string<A...> format, A&&... args) {
  if (!quiet) spdlog::info(format, std::forward<A>(args)...);
}

}  // namespace

RunDriver::RunDriver(const LearnerOptions& options, DriverHooks hooks)
    : o_(options),
      hooks_(std::move(hooks)),
      ckpt_path_(options.out_dir + "/latest.ckpt"),
      core_(options.config, options.threads) {}

int RunDriver::Run(LearnerFeed& feed) {
  const config::RunConfig& cfg = o_.config;
  std::filesystem::create_directories(o_.out_dir);
  for (const std::string& tmp : rl::RemoveStaleCheckpointTemps(ckpt_path_)) {
    Log(o_.quiet, "removed {}, left by a learner killed while writing a checkpoint", tmp);
  }
  if (!o_.resume_dir.empty()) {
    const std::string from = o_.resume_dir + "/latest.ckpt";
    core_.Restore(rl::ReadCheckpointFile(from));
    resumed_version_ = core_.min_version();
    Log(o_.quiet, "resumed from {} at {} episodes, version {}", from, core_.episodes(),
        core_.min_version());
  }
  feed.Start(core_, resumed_version_);
  metrics_ = std::make_unique<rl::MetricsWriter>(
      o_.out_dir + "/metrics.csv", !o_.resume_dir.empty(), core_.algorithm().MetricNames());
  floor_ = std::make_unique<FloorReport>(cfg, o_.threads);  // before the clock: not training
  start_ns_ = last_print_ns_ = last_progress_ns_ = last_wait_log_ns_ = MonotonicNs();
  start_episodes_ = core_.episodes();
  feed.Begin(core_);
  const std::int64_t total = cfg.run().episodes();
  const double stall_s = cfg.run().stall_timeout_s();
  bool stalled = false;
  std::string must_stop;
  while (!hooks_.StopRequested() && core_.episodes() < total) {
    feed.Gather(core_);
    // Before the update: the batch being gathered may hold the contested samples.
    must_stop = feed.StopBecause();
    if (!must_stop.empty()) break;
    std::vector<rl::UpdateStats> stats;
    if (feed.ReadyToUpdate(core_)) stats = core_.UpdateReady();
    feed.Updated(core_, !stats.empty());
    if (!stats.empty()) {
      last_progress_ns_ = MonotonicNs();
      WriteRound(stats, feed);
    }
    const double idle = SecondsSince(last_progress_ns_);
    feed.AfterRound(core_, idle);
    if (!feed.CanIdle()) continue;
    if (idle >= process::kWaitReportS && SecondsSince(last_wait_log_ns_) >= process::kWaitReportS) {
      Log(o_.quiet, "waiting {:.0f} s for {}", idle, feed.WaitingFor(core_));
      last_wait_log_ns_ = MonotonicNs();
    }
    if (stall_s > 0 && idle >= stall_s) {
      stalled = true;
      break;
    }
  }
  // A contested stop leaves a checkpoint even before the first update: what it stopped at is
  // then on disk beside the summary that says why.
  if (checkpointed_updates_ != core_.updates() || !must_stop.empty()) Checkpoint();
  if (!must_stop.empty()) {
    WriteSummary(feed, false, false, must_stop);
    spdlog::error(
        "stopped: {}; checkpoint {} written at version {} (the state before that batch); "
        "exiting {} (run.on_contested STOP)",
        must_stop, ckpt_path_, core_.min_version(), process::kExitContested);
    return process::kExitContested;
  }
  const bool stopped = hooks_.StopRequested() && !stalled && core_.episodes() < total;
  WriteSummary(feed, !stopped && !stalled, stalled, "");
  if (stalled) {
    spdlog::error(
        "stalled: no update for {:.0f} s (run.stall_timeout_s) while waiting for {}; checkpoint "
        "{} written at version {}; exiting {}",
        stall_s, feed.WaitingFor(core_), ckpt_path_, core_.min_version(), process::kExitStalled);
    return process::kExitStalled;
  }
  if (stopped) {
    spdlog::info("stopped by signal at {} episodes, version {}; checkpoint {} written",
                 core_.episodes(), core_.min_version(), ckpt_path_);
    return process::kExitOk;
  }
  feed.Finished(core_);
  Log(o_.quiet, "finished: {} episodes, version {}, checkpoint {}, metrics {}/metrics.csv",
      core_.episodes(), core_.min_version(), ckpt_path_, o_.out_dir);
  return process::kExitOk;
}

void RunDriver::Checkpoint() {
  rl::WriteCheckpointFile(ckpt_path_, core_.ToCheckpoint());
  checkpointed_updates_ = core_.updates();
}

void RunDriver::WriteRound(const std::vector<rl::UpdateStats>& stats, LearnerFeed& feed) {
  const std::int64_t now = MonotonicNs();
  const rl::RoundMetrics m =
      rl::MakeRoundMetrics(core_, stats, (now - start_ns_) * 1e-9, start_episodes_);
  metrics_->Write(m);
  floor_->AddRound(stats, m.update_s, m.wall_s);
  const bool done = core_.episodes() >= o_.config.run().episodes();
  if (core_.updates() % o_.config.run().checkpoint_every_updates() == 0 || done) Checkpoint();
  if (!o_.quiet && (done || (now - last_print_ns_) * 1e-9 >= kProgressEveryS)) {
    std::printf("%s%s%s\n", rl::ProgressLine(m, o_.config.run().episodes()).c_str(),
                feed.ProgressSuffix().c_str(), done ? floor_->ProgressText().c_str() : "");
    std::fflush(stdout);
    last_print_ns_ = now;
  }
}

// What the run saw, for people and for the tests: versions, whether it stayed reproducible, drops
// by cause, and the feed's own figures (acceptance per sender over DDS).
void RunDriver::WriteSummary(const LearnerFeed& feed, bool finished, bool stalled,
                             const std::string& stopped_because) const {
  eval::Json j;
  j.BeginObject().Key("finished").Bool(finished);
  j.Key("stalled").Bool(stalled);
  j.Key("stopped_because").Str(stopped_because);
  if (stalled) j.Key("waiting_for").Str(feed.WaitingFor(core_));
  j.Key("resumed_version").Int(resumed_version_);
  j.Key("episodes").Int(core_.episodes()).Key("version").Int(core_.min_version());
  j.Key("updates").Int(core_.updates());
  const std::string why = feed.NotReproducibleBecause(core_);
  j.Key("reproducible").Bool(why.empty()).Key("not_reproducible_because").Str(why);
  j.Key("fallback_slots").Int(core_.fallback_slots());
  j.Key("drops").BeginObject();
  for (const auto& [cause, n] : core_.drops()) j.Key(cause.c_str()).Int(n);
  j.EndObject();
  feed.AddToSummary(&j);
  if (floor_) floor_->AddToSummary(&j);
  j.EndObject();
  const std::string path = o_.out_dir + "/learner_summary.json";
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  std::fprintf(f, "%s\n", j.str().c_str());
  std::fclose(f);
}

}  // namespace uavmec::learner
