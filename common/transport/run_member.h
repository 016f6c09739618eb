// What every process that joins a run beside the learner shares (the rollout worker and the
// expert generator): joining a run (RunInfo and the config check) and watching the learner's
// liveness and finished flag. Exit codes and stop signals are process/process.h's.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "base/incarnation.h"
#include "config.pb.h"
#include "process/process.h"
#include "transport/endpoint.h"
#include "uavmec.h"

namespace uavmec::transport {

// A learner not heard for this long is taken for gone (when another one stands by).
inline constexpr double kLearnerHeardS = 3;

// What a process that joins a run is told on its command line (join_cli.h adds the flags): the
// same for the rollout worker and the expert generator.
struct JoinOptions {
  std::string config_path;  // the run config, as the learner's
  std::string run;          // the run name (the DDS partition)
  int domain = 0;
  std::optional<std::uint64_t> seed;  // overrides run.seed
  double learner_timeout_s = 30;      // for the RunInfo at the start
};

// The config file of `join` with its overrides (seed, run name), validated; throws
// config::ConfigError naming the field.
config::RunConfig LoadJoinConfig(const JoinOptions& join);

// Why a RunInfo will not do for this process ("" when it will): the config check, for one.
using RunInfoFilter = std::function<std::string(const uavmec_RunInfo&)>;

// Waits for the run's RunInfo (transient-local, so a late joiner gets it). One that fails
// CheckRunInfo (another protocol version, bad dimensions) or `filter` is logged and passed over,
// so that a stranger's sample cannot end this process while the real learner's is on its way.
// Throws ExitError: kExitConfigMismatch naming the refusal when no RunInfo that will do followed
// it within 2 s (or `timeout_s` ran out after one), kExitLearnerGone when none at all came within
// `timeout_s`; Stopped on a signal. Two samples that claim one learner incarnation with other
// contents are a contest (contest.h): with `stop_on_contested` it throws
// ExitError(kExitContested) naming both writers, else it warns and lets `filter` choose.
std::unique_ptr<uavmec_RunInfo> WaitForRunInfo(const RunSession& session, const std::string& run,
                                               int domain, double timeout_s,
                                               const RunInfoFilter& filter = nullptr,
                                               bool stop_on_contested = true);

// "" if `mine` has the learner's rollout config hash (config::RolloutConfigHash: learner-only
// fields do not count), else "config mismatch with the learner: <first differing field>".
std::string ConfigMismatch(const config::RunConfig& mine, const uavmec_RunInfo& info);
// Throws ExitError(kExitConfigMismatch) with ConfigMismatch's message unless it is "".
void CheckSameConfig(const config::RunConfig& mine, const uavmec_RunInfo& info);

// Whether two RunInfo samples say the same in every field: a second one that claims an
// incarnation already heard with other contents is a forgery of one of them (contest.h).
bool SameRunInfo(const uavmec_RunInfo& a, const uavmec_RunInfo& b);

// The learner config inside a RunInfo (its config_text); throws config::ConfigError.
config::RunConfig LearnerConfig(const uavmec_RunInfo& info);

// `mine` with what only the learner chooses (its --replicas, --groups, --async, --sync-lag) taken
// from RunInfo, so that a config file that does not repeat them is not a mismatch: the batch
// shape of a run is the learner's, as the protocol's episode ids are (docs/architecture.md).
config::RunConfig WithLearnersChoices(const config::RunConfig& mine, const uavmec_RunInfo& info);

// An incarnation as every process prints it (base/incarnation.h).
using uavmec::IncarnationText;

// The learners' LearnerStatus (best-effort, so read often). A process follows one learner
// incarnation (Follow): finished, expert_full, the silence clock and the wait figures are that
// learner's; others are remembered, with whether their status writer is alive.
class LearnerWatch {
 public:
  explicit LearnerWatch(const RunSession& session);
  // Before any Follow, every learner's status counts.
  void Follow(uint64_t incarnation);
  uint64_t followed() const { return incarnation_; }
  void Poll();
  bool finished() const { return finished_; }
  bool expert_full() const { return expert_full_; }
  // The followed learner's expert buffer fill as last heard (0 / 0 before any status).
  uint32_t expert_samples() const { return expert_samples_; }
  uint32_t expert_capacity() const { return expert_capacity_; }
  // Seconds since the followed learner's status was last taken (or since construction / the
  // last Rearm).
  double SilentFor() const;
  // Restarts the silence clock: a wait that begins now gives the learner the full timeout even
  // if this process was busy (not polling) before.
  void Rearm();
  // Whether the learner of `incarnation` was heard within kLearnerHeardS (it publishes its status
  // four times a second, busy or waiting; a learner never heard is not alive).
  bool Alive(uint64_t incarnation) const;
  // The followed learner's last word on what it needs: the batch (-1: none in particular) and
  // whether the (group, uav) sender's trajectory of it is missing.
  int64_t waiting_batch() const { return waiting_batch_; }
  bool Missing(uint32_t group, uint32_t uav, uint32_t num_uavs) const;

 private:
  Reader<uavmec_LearnerStatus> reader_;
  uint64_t incarnation_ = 0;
  bool following_ = false;
  std::map<uint64_t, int64_t> heard_ns_;  // incarnation -> when its status was last taken
  int64_t last_heard_ns_;
  bool finished_ = false;
  bool expert_full_ = false;
  uint32_t expert_samples_ = 0, expert_capacity_ = 0;
  int64_t waiting_batch_ = -1;
  std::vector<uint32_t> missing_;
};

}  // namespace uavmec::transport
