// Metrics of a learning run: one CSV row per update round (the in-process driver and the DDS
// learner write the same columns: the run's figures, then the algorithm's own columns, then the
// drops), and a one-line progress summary for the terminal.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "rl/learner_core.h"

namespace uavmec::rl {

struct RoundMetrics {
  std::int64_t update = 0, version = 0, episodes = 0, env_steps = 0;
  double wall_s = 0, episodes_per_s = 0;
  std::vector<double> episode_means;  // kNumEpisodeFields, per world episode
  UpdateStats mean_stats;             // averaged over the agents updated this round
  std::int64_t drops = 0;
  // Slots played on a fallback peer position so far (LearnerCore::fallback_slots): a sync run
  // is on the bit-reproducible path while this column is 0.
  std::int64_t fallback_slots = 0;
  // LearnerCore::last_policy_lag_mean / _max of this round.
  double policy_lag_mean = 0;
  std::int64_t policy_lag_max = 0;
  // LearnerCore::last_update_s of this round.
  double update_s = 0;
};

// Averages the per-agent stats of one round, figure by figure; samples are summed.
UpdateStats AverageStats(const std::vector<UpdateStats>& stats);

// The row of the round `core` just finished: `stats` are its agents' update stats, wall_s the
// training time so far, start_episodes the episodes already learned when the clock started.
RoundMetrics MakeRoundMetrics(const LearnerCore& core, const std::vector<UpdateStats>& stats,
                              double wall_s, std::int64_t start_episodes);

class MetricsWriter {
 public:
  // Creates (or, with append, continues) path with the algorithm's columns after the run's;
  // throws std::runtime_error naming it on failure.
  MetricsWriter(const std::string& path, bool append, std::vector<std::string> algorithm_columns);
  ~MetricsWriter();
  MetricsWriter(const MetricsWriter&) = delete;
  MetricsWriter& operator=(const MetricsWriter&) = delete;

  void Write(const RoundMetrics& m);

 private:
  std::FILE* file_;
  std::vector<std::string> algorithm_columns_;
};

std::string ProgressLine(const RoundMetrics& m, std::int64_t total_episodes);

}  // namespace uavmec::rl
