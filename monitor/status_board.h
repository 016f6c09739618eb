// What `uavmec_monitor status` shows: the learners, workers and expert generators of a domain (or
// run) as a table, fed from LearnerStatus, WorkerStatus and ExpertStatus samples and from their
// liveliness. Plain data in, text
// out: unit-tested without DDS.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "uavmec.h"

namespace uavmec::monitor {

// A process not heard for this long is shown as "quiet" (the learner publishes 4x a second, a
// worker after every batch, the expert after every message, both every second while they wait).
inline constexpr double kQuietS = 3;
// Episodes per second are measured over at least this long a window.
inline constexpr double kRateWindowS = 2;

class StatusBoard {
 public:
  // `now_s` is any monotonic clock in seconds, the same for every call.
  void OnLearner(const uavmec_LearnerStatus& s, double now_s);
  void OnWorker(const uavmec_WorkerStatus& s, double now_s);
  void OnExpert(const uavmec_ExpertStatus& s, double now_s);
  // The process's status writer lost its liveliness (killed, or cut off past the lease): it is
  // shown LOST until a sample of it arrives again.
  void OnLost(const std::string& process_id);

  // The table: a learner section (run, process, version, episodes, ep/s, policy lag, expert
  // buffer, drops by cause, state) and a worker section (run, group, uav, host, version,
  // batches, peer timeouts, last seen, state), sorted by run, group and uav, and an expert section
  // (run, host, what it does, messages and samples sent, episodes, the learner's buffer as it
  // heard of it, last seen, state), sorted by run and process.
  std::string Render(double now_s) const;

  // "live", "quiet" or "LOST" for a process seen, "" for one never seen.
  std::string StateOf(const std::string& process_id, double now_s) const;
  // Episodes per second of a learner, measured between its samples (0 until a window passed).
  double EpisodesPerSecond(const std::string& process_id) const;

 private:
  struct Seen {
    double last_s = 0;
    bool lost = false;
  };
  struct LearnerRow {
    uavmec_LearnerStatus status{};  // sequences not kept: `missing` is summarised as a count
    std::uint32_t missing = 0;
    double window_start_s = 0, rate = 0;
    std::uint32_t window_start_episodes = 0;
    bool has_window = false;
  };
  std::string State(const Seen& seen, double now_s) const;

  std::map<std::string, Seen> seen_;
  std::map<std::string, LearnerRow> learners_;
  std::map<std::string, uavmec_WorkerStatus> workers_;
  std::map<std::string, uavmec_ExpertStatus> experts_;
};

// The host of a "role@host:pid" process id ("?" when it has none).
std::string HostOf(const std::string& process_id);

}  // namespace uavmec::monitor
