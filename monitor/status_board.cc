#include "monitor/status_board.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <tuple>
#include <vector>

namespace uavmec::monitor {
namespace {

// The non-zero drop counters as "stale 3, dims 1", or "none".
std::string Drops(const uavmec_LearnerStatus& s) {
  const std::pair<const char*, std::uint32_t> causes[] = {
      {"stale", s.dropped_stale},
      {"future", s.dropped_future},
      {"dims", s.dropped_dims},
      {"range", s.dropped_range},
      {"non_finite", s.dropped_non_finite},
      {"run", s.dropped_run},
      {"incomplete_world", s.dropped_incomplete_world},
      {"duplicate", s.dropped_duplicate},
      {"impostor", s.dropped_impostor},
      {"expert", s.dropped_expert},
      {"expert_overflow", s.dropped_expert_overflow},
      {"gaps", s.fragment_gaps}};
  std::string out;
  for (const auto& [name, n] : causes) {
    if (n == 0) continue;
    if (!out.empty()) out += ", ";
    out += std::string(name) + " " + std::to_string(n);
  }
  return out.empty() ? "none" : out;
}

}  // namespace

std::string HostOf(const std::string& process_id) {
  const auto at = process_id.find('@');
  const auto colon = process_id.rfind(':');
  if (at == std::string::npos || colon == std::string::npos || colon < at) return "?";
  return process_id.substr(at + 1, colon - at - 1);
}

void StatusBoard::OnLearner(const uavmec_LearnerStatus& s, double now_s) {
  const std::string id = s.process_id;
  seen_[id] = Seen{now_s, false};
  LearnerRow& row = learners_[id];
  if (!row.has_window || s.episodes < row.window_start_episodes) {
    row.has_window = true;
    row.window_start_s = now_s;
    row.window_start_episodes = s.episodes;
    row.rate = 0;
  } else if (now_s - row.window_start_s >= kRateWindowS) {
    row.rate = (s.episodes - row.window_start_episodes) / (now_s - row.window_start_s);
    row.window_start_s = now_s;
    row.window_start_episodes = s.episodes;
  }
  row.status = s;
  row.status.missing = {};  // the loaned buffer is not ours to keep
  row.missing = s.missing._length;
}

void StatusBoard::OnWorker(const uavmec_WorkerStatus& s, double now_s) {
  const std::string id = s.process_id;
  seen_[id] = Seen{now_s, false};
  workers_[id] = s;
}

void StatusBoard::OnExpert(const uavmec_ExpertStatus& s, double now_s) {
  const std::string id = s.process_id;
  seen_[id] = Seen{now_s, false};
  experts_[id] = s;
}

void StatusBoard::OnLost(const std::string& process_id) {
  const auto it = seen_.find(process_id);
  if (it != seen_.end()) it->second.lost = true;
}

std::string StatusBoard::State(const Seen& seen, double now_s) const {
  if (seen.lost) return "LOST";
  return now_s - seen.last_s > kQuietS ? "quiet" : "live";
}

std::string StatusBoard::StateOf(const std::string& process_id, double now_s) const {
  const auto it = seen_.find(process_id);
  return it == seen_.end() ? "" : State(it->second, now_s);
}

double StatusBoard::EpisodesPerSecond(const std::string& process_id) const {
  const auto it = learners_.find(process_id);
  return it == learners_.end() ? 0 : it->second.rate;
}

std::string StatusBoard::Render(double now_s) const {
  std::ostringstream o;
  char line[512];
  o << "learners: " << learners_.size() << "\n";
  for (const auto& [id, row] : learners_) {
    const uavmec_LearnerStatus& s = row.status;
    const Seen& seen = seen_.at(id);
    std::snprintf(line, sizeof line,
                  "  %-5s %-24s run %-16s v%-6u episodes %-7u %7.1f ep/s  lag %.2f/%u  expert "
                  "%u/%u  seen %.1f s ago\n",
                  State(seen, now_s).c_str(), id.c_str(), s.run_id, s.version, s.episodes, row.rate,
                  s.policy_lag_mean, s.policy_lag_max, s.expert_samples, s.expert_capacity,
                  now_s - seen.last_s);
    o << line;
    o << "        drops: " << Drops(s) << (s.reproducible ? "" : "  (off the reproducible path)")
      << (s.finished ? "  finished" : "") << "\n";
    if (s.contested[0] != '\0') o << "        CONTESTED: " << s.contested << "\n";
    if (s.waiting_for[0] != '\0') {
      o << "        waiting for " << s.waiting_for;
      if (row.missing) o << " (" << row.missing << " senders missing)";
      o << "\n";
    }
  }
  std::vector<std::tuple<std::string, std::uint32_t, std::uint32_t, std::string>> order;
  for (const auto& [id, w] : workers_) order.emplace_back(w.run_id, w.group, w.uav, id);
  std::sort(order.begin(), order.end());
  o << "workers: " << workers_.size() << "\n";
  if (!workers_.empty()) {
    std::snprintf(line, sizeof line, "  %-5s %-16s %5s %4s %-16s %8s %8s %9s %9s  %s\n", "state",
                  "run", "group", "uav", "host", "version", "batches", "timeouts", "seen(s)",
                  "waiting for");
    o << line;
  }
  for (const auto& [run, group, uav, id] : order) {
    const uavmec_WorkerStatus& w = workers_.at(id);
    const Seen& seen = seen_.at(id);
    std::snprintf(line, sizeof line, "  %-5s %-16s %5u %4u %-16s %8u %8u %9u %9.1f  %s\n",
                  State(seen, now_s).c_str(), w.run_id, w.group, w.uav, HostOf(id).c_str(),
                  w.version, w.batches, w.timeouts, now_s - seen.last_s,
                  w.waiting_for[0] ? w.waiting_for : "-");
    o << line;
    if (w.contested[0] != '\0') o << "        CONTESTED: " << w.contested << "\n";
  }
  std::vector<std::pair<std::string, std::string>> expert_order;
  for (const auto& [id, e] : experts_) expert_order.emplace_back(e.run_id, id);
  std::sort(expert_order.begin(), expert_order.end());
  o << "experts: " << experts_.size() << "\n";
  if (!experts_.empty()) {
    std::snprintf(line, sizeof line, "  %-5s %-16s %-16s %-9s %8s %10s %8s %15s %9s  %s\n", "state",
                  "run", "host", "doing", "messages", "samples", "episodes", "learner buffer",
                  "seen(s)", "waiting for");
    o << line;
  }
  for (const auto& [run, id] : expert_order) {
    const uavmec_ExpertStatus& e = experts_.at(id);
    const Seen& seen = seen_.at(id);
    const std::string buffer = std::to_string(e.learner_samples) + "/" +
                               std::to_string(e.learner_capacity) + (e.learner_full ? " full" : "");
    std::snprintf(line, sizeof line, "  %-5s %-16s %-16s %-9s %8u %10llu %8u %15s %9.1f  %s\n",
                  State(seen, now_s).c_str(), e.run_id, HostOf(id).c_str(), e.state, e.batches,
                  static_cast<unsigned long long>(e.samples), e.episodes, buffer.c_str(),
                  now_s - seen.last_s, e.waiting_for[0] ? e.waiting_for : "-");
    o << line;
  }
  return o.str();
}

}  // namespace uavmec::monitor
