// Which learner a rollout worker follows and the weights it holds from it (docs/operations.md,
// "The learner's identity"), without DDS: the worker feeds it the learners whose RunInfo passed
// its checks and the weights that passed validation and the ownership check, and asks it which
// version to import. Unit-tested with plain values.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "rl/actor.h"

namespace uavmec::worker {

struct LearnerInfo {
  std::string id;                // "learner@host:pid"
  std::int64_t resumed_version;  // -1 for a fresh run
};

class WeightsFollower {
 public:
  // The followed learner's versions kept: the one in use, the next one, and one spare (a sync
  // worker never needs more, see WaitForVersion).
  static constexpr size_t kKeptVersions = 3;

  WeightsFollower(std::uint64_t incarnation, LearnerInfo learner);

  std::uint64_t followed() const { return followed_; }
  bool Knows(std::uint64_t incarnation) const { return learners_.count(incarnation) > 0; }
  const LearnerInfo& learner(std::uint64_t incarnation) const { return learners_.at(incarnation); }
  // A learner this worker may follow once its own is gone (its RunInfo passed the checks).
  void Accept(std::uint64_t incarnation, LearnerInfo info);

  // Weights of this UAV from learner `incarnation`: the followed learner's are kept by version
  // (the newest kKeptVersions), another learner's newest only, aside.
  void Offer(std::uint64_t incarnation, rl::ActorWeights weights);

  // When the followed learner is not alive and an accepted one that offered weights is: follow
  // that one (its newest weights become the held ones) and return the incarnation left.
  std::optional<std::uint64_t> SwitchIfGone(const std::function<bool(std::uint64_t)>& alive);

  // The followed learner's held versions: the smallest at or above `version`, the newest.
  std::optional<std::int64_t> FirstAtLeast(std::int64_t version) const;
  std::optional<std::int64_t> Newest() const;
  const rl::ActorWeights& Weights(std::int64_t version) const { return held_.at(version); }
  // Drops a held version (its shape did not fit the worker's networks).
  void Discard(std::int64_t version) { held_.erase(version); }

 private:
  std::uint64_t followed_;
  std::map<std::uint64_t, LearnerInfo> learners_;
  std::map<std::uint64_t, std::unique_ptr<rl::ActorWeights>> candidates_;  // others' newest
  std::map<std::int64_t, rl::ActorWeights> held_;                          // by version
};

}  // namespace uavmec::worker
