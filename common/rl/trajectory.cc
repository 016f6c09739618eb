#include "rl/trajectory.h"

namespace uavmec::rl {

void Trajectory::Resize() {
  const std::size_t n = static_cast<std::size_t>(replicas) * steps;
  obs.resize(n * obs_dim);
  a1.resize(n * flight_dim);
  a2.resize(n * alloc_dim);
  logp_flight.resize(n);
  logp_alloc.resize(n);
  reward.resize(n);
  terms.resize(n * kNumRawRewardTerms);
  done.resize(n);
  episode.resize(static_cast<std::size_t>(kNumEpisodeFields) * replicas);
}

}  // namespace uavmec::rl
