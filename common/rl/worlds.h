// Joining a round's trajectories into worlds, for the algorithms with a centralised critic
// (MAPPO, MADDPG): a world is one group's episode batch, and its N UAVs' trajectories share
// (group, first episode).
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "rl/algorithm.h"

namespace uavmec::rl {

struct JoinedWorlds {
  // members[w][u]: UAV u's trajectory of world w; worlds numbered in the order the round lists
  // them (which the learner core fixes).
  std::vector<std::vector<const Trajectory*>> members;
  std::map<std::pair<int, std::int64_t>, int> index;  // (group, first episode) -> w

  int IndexOf(const Trajectory& t) const { return index.at({t.group, t.first_episode}); }
};

// Throws std::logic_error if a world lacks a UAV or has one twice (the core hands whole worlds
// to an algorithm that joins them).
JoinedWorlds JoinWorlds(const Round& round, int num_uavs);

}  // namespace uavmec::rl
