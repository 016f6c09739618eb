#include "rollout_worker/weights_follower.h"

#include <utility>

namespace uavmec::worker {

WeightsFollower::WeightsFollower(std::uint64_t incarnation, LearnerInfo learner)
    : followed_(incarnation) {
  learners_.emplace(incarnation, std::move(learner));
}

void WeightsFollower::Accept(std::uint64_t incarnation, LearnerInfo info) {
  learners_.emplace(incarnation, std::move(info));
}

void WeightsFollower::Offer(std::uint64_t incarnation, rl::ActorWeights weights) {
  if (incarnation != followed_) {
    auto& newest = candidates_[incarnation];
    if (!newest || newest->version < weights.version) {
      newest = std::make_unique<rl::ActorWeights>(std::move(weights));
    }
    return;
  }
  const std::int64_t version = weights.version;
  held_.insert_or_assign(version, std::move(weights));
  while (held_.size() > kKeptVersions) held_.erase(held_.begin());
}

std::optional<std::uint64_t> WeightsFollower::SwitchIfGone(
    const std::function<bool(std::uint64_t)>& alive) {
  if (alive(followed_)) return std::nullopt;
  for (auto it = candidates_.begin(); it != candidates_.end(); ++it) {
    if (!Knows(it->first) || !alive(it->first)) continue;
    const std::uint64_t left = followed_;
    followed_ = it->first;
    held_.clear();
    const std::int64_t version = it->second->version;
    held_.emplace(version, std::move(*it->second));
    candidates_.erase(it);
    return left;
  }
  return std::nullopt;
}

std::optional<std::int64_t> WeightsFollower::FirstAtLeast(std::int64_t version) const {
  const auto it = held_.lower_bound(version);
  if (it == held_.end()) return std::nullopt;
  return it->first;
}

std::optional<std::int64_t> WeightsFollower::Newest() const {
  if (held_.empty()) return std::nullopt;
  return held_.rbegin()->first;
}

}  // namespace uavmec::worker
