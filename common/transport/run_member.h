// What every process that joins a run beside the learner shares (the rollout worker and the
// expert generator): exit codes, stop signals, joining a run (RunInfo and the config check) and
// watching the learner's liveness and finished flag.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "config.pb.h"
#include "transport/endpoint.h"
#include "uavmec.h"

namespace uavmec::transport {

// Process exit codes of uavmec_worker and uavmec_expert.
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 2;           // bad flags, unreadable config, DDS failure
inline constexpr int kExitConfigMismatch = 3;  // RunInfo disagrees with this process's config
inline constexpr int kExitLearnerGone = 4;     // no learner heard for the learner timeout

// A failure that ends the process with `code()`; what() is the message for stderr.
class ExitError : public std::runtime_error {
 public:
  ExitError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// Thrown out of any wait once SIGINT or SIGTERM arrived: the process unwinds (DDS entities are
// deleted by RAII) and exits 0 without finishing its batch.
class Stopped : public std::exception {
 public:
  const char* what() const noexcept override { return "stopped by signal"; }
};

// SIGINT / SIGTERM set a flag that StopRequested reads; no SA_RESTART, so sleeps end early.
void InstallStopHandlers();
bool StopRequested();
// Throws Stopped if StopRequested().
void ThrowIfStopped();

// The first field (in declaration order, depth first) whose value differs, as
// "scenario.num_sds is 50 here, 100 at the learner"; empty if none does.
std::string ConfigDifference(const config::RunConfig& mine, const config::RunConfig& learners);

// Waits for the run's RunInfo (transient-local, so a late joiner gets it) and checks it with
// CheckRunInfo. Throws ExitError: kExitConfigMismatch for another protocol version or an invalid
// RunInfo, kExitLearnerGone when none arrives within `timeout_s`; Stopped on a signal.
std::unique_ptr<uavmec_RunInfo> WaitForRunInfo(const RunSession& session, const std::string& run,
                                               int domain, double timeout_s);

// Throws ExitError(kExitConfigMismatch) naming the first differing field unless `mine` has the
// learner's rollout config hash (config::RolloutConfigHash: learner-only fields do not count).
void CheckSameConfig(const config::RunConfig& mine, const uavmec_RunInfo& info);

// The learner's LearnerStatus (best-effort, so read often): when it was last heard and whether it
// said finished / expert_full. Poll() takes what arrived.
class LearnerWatch {
 public:
  explicit LearnerWatch(const RunSession& session);
  void Poll();
  bool finished() const { return finished_; }
  bool expert_full() const { return expert_full_; }
  // Seconds since a status was last taken (or since construction / the last Rearm).
  double SilentFor() const;
  // Restarts the silence clock: a wait that begins now gives the learner the full timeout even
  // if this process was busy (not polling) before.
  void Rearm();

 private:
  Reader<uavmec_LearnerStatus> reader_;
  int64_t last_heard_ns_;
  bool finished_ = false;
  bool expert_full_ = false;
};

}  // namespace uavmec::transport
