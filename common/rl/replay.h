// The replay buffer of the off-policy learners (DDPG, MADDPG; docs/model.md section 9): a ring of
// transitions in arrival order, the oldest overwritten once it holds `capacity`. Whole episodes
// are appended slot by slot, so the next state o' of transition i is the observation of
// transition i + 1 (mod capacity) unless i ends its episode: the wire carries no o', and the
// transition just before the write position always ends an episode, so every stored
// transition's successor is still there. Storage grows with use up to capacity.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/rng.h"
#include "checkpoint.pb.h"

namespace uavmec::rl {

class ReplayBuffer {
 public:
  ReplayBuffer(int obs_width, int action_width, int reward_width, std::int64_t capacity);

  int obs_width() const { return obs_width_; }
  int action_width() const { return action_width_; }
  int reward_width() const { return reward_width_; }
  std::int64_t capacity() const { return capacity_; }
  std::int64_t size() const { return size_; }
  std::int64_t added() const { return added_; }  // transitions ever appended

  // One transition (obs_width, action_width and reward_width floats).
  void Append(const float* obs, const float* action, const float* reward, bool done);

  // `count` indices drawn uniformly with replacement from the stored transitions.
  void Sample(Rng& rng, int count, std::vector<std::int64_t>* indices) const;

  const float* obs(std::int64_t i) const { return &obs_[i * obs_width_]; }
  const float* action(std::int64_t i) const { return &action_[i * action_width_]; }
  const float* reward(std::int64_t i) const { return &reward_[i * reward_width_]; }
  bool done(std::int64_t i) const { return done_[i] != 0; }
  // The index of the transition that follows i in its episode (meaningful when !done(i)).
  std::int64_t Next(std::int64_t i) const { return (i + 1) % capacity_; }

  void Save(checkpoint::ReplayState* out) const;
  // Throws std::invalid_argument naming `what` and the rule broken: widths, capacity, size, the
  // write position, the value counts, done flags other than 0 / 1, or a newest transition that
  // does not end an episode (its successor would be read unwritten).
  void Load(const checkpoint::ReplayState& in, const std::string& what);

 private:
  int obs_width_, action_width_, reward_width_;
  std::int64_t capacity_, size_ = 0, next_ = 0, added_ = 0;
  std::vector<float> obs_, action_, reward_;
  std::vector<std::uint8_t> done_;
};

}  // namespace uavmec::rl
