// One learner run's life, whatever feeds it (docs/architecture.md, "The learner"): the resume from
// a checkpoint, the metrics file, the checkpoint cadence (run.checkpoint_every_updates, and at the
// end), the progress line, the idle report and the stall policy (run.stall_timeout_s), the stop
// on SIGINT / SIGTERM with a checkpoint, and learner_summary.json. A LearnerFeed brings the
// trajectories and expert samples to the core and takes its weights away: the in-process worlds
// (inprocess.h) or the DDS topics (dds_learner.h). Neither knows the run's life; the driver knows
// no transport.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "eval/json.h"
#include "learner/floor_report.h"
#include "learner/options.h"
#include "process/process.h"
#include "rl/learner_core.h"
#include "rl/metrics.h"

namespace uavmec::learner {

class LearnerFeed {
 public:
  virtual ~LearnerFeed() = default;

  // Once, after any resume (resumed_version: the checkpoint's version, or -1), before the metrics
  // file is opened: whatever must hold before the run may start (the DDS learner refuses to run
  // beside another learner of the run; the in-process one fills its expert buffer).
  virtual void Start(rl::LearnerCore& core, std::int64_t resumed_version) = 0;
  // Once, when the run starts: the first weights go out (DDS: RunInfo and weights; in process:
  // the first batch is played with them).
  virtual void Begin(rl::LearnerCore& core) = 0;
  // Each turn of the loop, before the update is tried: brings in what arrived (DDS: a short wait
  // for data, then the samples taken; in process: the next batch's rollout started beside the
  // update when run.sync_lag is 1).
  virtual void Gather(rl::LearnerCore& core) = 0;
  // Whether the core may update now (DDS: not while the expert buffer is filling).
  virtual bool ReadyToUpdate(const rl::LearnerCore& core) const = 0;
  // After the update was tried (`updated`: it ran): the new weights go out.
  virtual void Updated(rl::LearnerCore& core, bool updated) = 0;
  // After the round's metrics and checkpoint: the rest of the turn (in process: the next batch
  // played and handed to the core; DDS: the status topic and the weights republished while idle).
  virtual void AfterRound(rl::LearnerCore& core, double idle_s) = 0;

  // Whether the run can go without an update for a while: a feed of other processes waits for
  // them (idle report, stall policy); the in-process worlds play every batch themselves, so a long
  // round is work, not a wait.
  virtual bool CanIdle() const = 0;
  // What the next update waits for, in words (asked only of a feed that can idle).
  virtual std::string WaitingFor(const rl::LearnerCore& core) const = 0;
  // Why the run is off the bit-reproducible path ("" while it is on it).
  virtual std::string NotReproducibleBecause(const rl::LearnerCore& core) const = 0;
  // Why the run must stop now, before the next update ("" while it goes on): a contested stream
  // under run.on_contested STOP (transport/contest.h). The driver then writes the checkpoint of
  // the state before the batch being gathered and exits kExitContested.
  virtual std::string StopBecause() const { return ""; }
  // Appended to each progress line.
  virtual std::string ProgressSuffix() const { return ""; }
  // The feed's own figures for learner_summary.json (keys of the summary's object).
  virtual void AddToSummary(eval::Json* /*json*/) const {}
  // The run learned run.episodes: tell whoever listens (DDS: "finished" on the status topic).
  virtual void Finished(rl::LearnerCore& /*core*/) {}
};

// How the driver ends a run, for the tests: by signal (the process's StopRequested) or by a
// predicate the test gives.
struct DriverHooks {
  std::function<bool()> stop_requested;  // empty: process::StopRequested

  bool StopRequested() const {
    return stop_requested ? stop_requested() : process::StopRequested();
  }
};

class RunDriver {
 public:
  RunDriver(const LearnerOptions& options, DriverHooks hooks = {});
  RunDriver(const RunDriver&) = delete;
  RunDriver& operator=(const RunDriver&) = delete;

  // Runs the training to run.episodes, a stop or a stall; returns the exit code (kExitOk done or
  // stopped, kExitStalled after run.stall_timeout_s without an update, kExitContested when the
  // feed says it must stop). The checkpoint of the last update and learner_summary.json are
  // written on every one of those paths.
  int Run(LearnerFeed& feed);

  rl::LearnerCore& core() { return core_; }

 private:
  void WriteRound(const std::vector<rl::UpdateStats>& stats, LearnerFeed& feed);
  void Checkpoint();
  void WriteSummary(const LearnerFeed& feed, bool finished, bool stalled,
                    const std::string& stopped_because) const;

  const LearnerOptions o_;
  const DriverHooks hooks_;
  const std::string ckpt_path_;
  rl::LearnerCore core_;
  std::unique_ptr<rl::MetricsWriter> metrics_;
  std::unique_ptr<FloorReport> floor_;  // learner_summary.json's "floor"
  std::int64_t resumed_version_ = -1;
  std::int64_t start_ns_ = 0, last_print_ns_ = 0, last_progress_ns_ = 0, last_wait_log_ns_ = 0;
  std::int64_t start_episodes_ = 0;
  std::int64_t checkpointed_updates_ = -1;
};

}  // namespace uavmec::learner
