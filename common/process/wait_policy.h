// The one wait policy of every process that joins a run (the rollout worker and the expert
// generator; docs/operations.md, "Waits and stalls"): while a wait lasts, the process refreshes
// its status every second, says in a log line every kWaitReportS what it waits for and how long
// the learner has been silent, and once run.stall_timeout_s has passed (0: wait on) gives up with
// kExitStalled and a message naming the wait. It knows no transport: the process hands it the
// status publisher and the learner's silence clock.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace uavmec::process {

// How often a process that waits says what it waits for (log line).
inline constexpr double kWaitReportS = 5;
// How often a waiting process refreshes its status topic.
inline constexpr double kWaitStatusS = 1;

class WaitPolicy {
 public:
  struct Hooks {
    std::function<void()> publish_status;      // may be empty (a process without a status topic)
    std::function<double()> learner_silent_s;  // seconds since the learner was last heard
  };
  // `stall_timeout_s` is the learner's run.stall_timeout_s; 0 waits for ever.
  WaitPolicy(double stall_timeout_s, Hooks hooks);

  // Called again and again while one wait that began at `since_ns` (MonotonicNs) lasts, at least
  // every 50 ms: records `what` as what the process waits for, publishes the status and logs when
  // due, throws Stopped on a signal and ExitError(kExitStalled) once the stall timeout is over.
  void Waiting(std::int64_t since_ns, const std::string& what);
  // The wait is over: nothing is waited for any more.
  void Done() { waiting_for_.clear(); }
  // What the process waits for now ("" when it works), for its status topic.
  const std::string& waiting_for() const { return waiting_for_; }
  // Publishes the status now and restarts its one-second cadence.
  void PublishStatus();

 private:
  const std::int64_t stall_ns_;
  Hooks hooks_;
  std::string waiting_for_;
  std::int64_t next_status_ns_ = 0, next_log_ns_ = 0;
};

}  // namespace uavmec::process
