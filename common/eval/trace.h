// The JSON-lines trace of an evaluation: a layout line, one line per (episode, slot, uav) and one
// per episode (format in README.md). It says exactly what the simulator computed, in %.17g.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "config/config.h"
#include "eval/json.h"
#include "sim/layout.h"
#include "sim/world.h"

namespace uavmec::eval {

class TraceWriter {
 public:
  // Throws std::runtime_error naming the path if it cannot be opened.
  explicit TraceWriter(const std::string& path);
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;

  // After the first World::Reset: uav_start is episode 0's start.
  void WriteLayout(const config::RunConfig& config, const sim::SimParams& params,
                   const sim::Layout& layout, const sim::World& world);
  // After World::Step of `slot`, for replica r playing `episode`.
  void WriteSlot(std::int64_t episode, int slot, const sim::World& world, int r);
  void WriteEpisode(std::int64_t episode, const std::vector<sim::EpisodeStats>& per_uav);

 private:
  void Emit();
  std::FILE* file_;
  std::string path_;
  Json json_;
};

}  // namespace uavmec::eval
