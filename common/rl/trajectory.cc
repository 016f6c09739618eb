#include "rl/trajectory.h"

namespace uavmec::rl {

void Trajectory::Resize() {
  const std::size_t n = static_cast<std::size_t>(agent_steps());
#define UAVMEC_RESIZE_STEP_FIELD(name, wire, type, width, rule) name.resize(n* Width(width));
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_RESIZE_STEP_FIELD)
#undef UAVMEC_RESIZE_STEP_FIELD
  episode.resize(static_cast<std::size_t>(kNumEpisodeFields) * replicas);
}

std::string Trajectory::MisSizedField() const {
  const std::size_t n = static_cast<std::size_t>(agent_steps());
#define UAVMEC_CHECK_STEP_FIELD(name, wire, type, width, rule) \
  if (name.size() != n * Width(width)) return #name;
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_CHECK_STEP_FIELD)
#undef UAVMEC_CHECK_STEP_FIELD
  if (episode.size() != static_cast<std::size_t>(kNumEpisodeFields) * replicas) return "episode";
  return "";
}

}  // namespace uavmec::rl
