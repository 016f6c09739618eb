#include "rl/replay.h"

#include <algorithm>
#include <stdexcept>

namespace uavmec::rl {

ReplayBuffer::ReplayBuffer(int obs_width, int action_width, int reward_width, std::int64_t capacity)
    : obs_width_(obs_width),
      action_width_(action_width),
      reward_width_(reward_width),
      capacity_(capacity) {
  if (capacity <= 0) throw std::invalid_argument("replay buffer: capacity must be positive");
}

void ReplayBuffer::Append(const float* obs, const float* action, const float* reward, bool done) {
  if (size_ < capacity_) {
    // Still growing: the write position is the end.
    obs_.insert(obs_.end(), obs, obs + obs_width_);
    action_.insert(action_.end(), action, action + action_width_);
    reward_.insert(reward_.end(), reward, reward + reward_width_);
    done_.push_back(done ? 1 : 0);
    ++size_;
  } else {
    std::copy(obs, obs + obs_width_, &obs_[next_ * obs_width_]);
    std::copy(action, action + action_width_, &action_[next_ * action_width_]);
    std::copy(reward, reward + reward_width_, &reward_[next_ * reward_width_]);
    done_[next_] = done ? 1 : 0;
  }
  next_ = (next_ + 1) % capacity_;
  ++added_;
}

void ReplayBuffer::Sample(Rng& rng, int count, std::vector<std::int64_t>* indices) const {
  if (size_ == 0) throw std::logic_error("replay buffer: sampling an empty buffer");
  indices->resize(count);
  for (int i = 0; i < count; ++i) {
    (*indices)[i] = static_cast<std::int64_t>(rng.Next() % static_cast<std::uint64_t>(size_));
  }
}

void ReplayBuffer::Save(checkpoint::ReplayState* out) const {
  out->set_capacity(capacity_);
  out->set_size(size_);
  out->set_next(next_);
  out->set_added(added_);
  out->set_obs_width(obs_width_);
  out->set_action_width(action_width_);
  out->set_reward_width(reward_width_);
  out->mutable_obs()->Add(obs_.begin(), obs_.end());
  out->mutable_action()->Add(action_.begin(), action_.end());
  out->mutable_reward()->Add(reward_.begin(), reward_.end());
  out->set_done(std::string(done_.begin(), done_.end()));
}

void ReplayBuffer::Load(const checkpoint::ReplayState& in, const std::string& what) {
  // A checkpoint may come from another build or another hand: every rule a later Sample or
  // Next relies on is checked, and the refusal names the rule.
  auto refuse = [&](const std::string& why) {
    throw std::invalid_argument("checkpoint: " + what + " replay buffer: " + why);
  };
  auto str = [](std::int64_t v) { return std::to_string(v); };
  if (in.obs_width() != obs_width_ || in.action_width() != action_width_ ||
      in.reward_width() != reward_width_) {
    refuse("widths (obs, action, reward) " + str(in.obs_width()) + ", " + str(in.action_width()) +
           ", " + str(in.reward_width()) + " differ from this config's " + str(obs_width_) + ", " +
           str(action_width_) + ", " + str(reward_width_));
  }
  if (in.capacity() != capacity_) {
    refuse("capacity " + str(in.capacity()) + " differs from ddpg.replay_capacity " +
           str(capacity_));
  }
  const std::int64_t n = in.size();
  if (n < 0 || n > capacity_) refuse("size " + str(n) + " outside [0, capacity]");
  // While the ring fills, the write position is its end; once full it is the oldest entry.
  if (n < capacity_ ? in.next() != n : (in.next() < 0 || in.next() >= capacity_)) {
    refuse("next " + str(in.next()) + " is not a write position for size " + str(n) +
           " (the size itself while filling, in [0, capacity) once full)");
  }
  if (in.added() < n) refuse("added " + str(in.added()) + " below size " + str(n));
  if (in.obs_size() != n * obs_width_) refuse("obs holds " + str(in.obs_size()) + " values");
  if (in.action_size() != n * action_width_) {
    refuse("action holds " + str(in.action_size()) + " values");
  }
  if (in.reward_size() != n * reward_width_) {
    refuse("reward holds " + str(in.reward_size()) + " values");
  }
  if (static_cast<std::int64_t>(in.done().size()) != n) {
    refuse("done holds " + str(static_cast<std::int64_t>(in.done().size())) + " flags");
  }
  for (std::int64_t i = 0; i < n; ++i) {
    if (in.done()[i] != 0 && in.done()[i] != 1) refuse("done[" + str(i) + "] is neither 0 nor 1");
  }
  // The newest transition ends an episode (whole episodes are appended): were it not, a draw of
  // it would read a successor that was never written.
  if (n > 0 && in.done()[(in.next() + capacity_ - 1) % capacity_] != 1) {
    refuse("the newest transition does not end an episode");
  }
  obs_.assign(in.obs().begin(), in.obs().end());
  action_.assign(in.action().begin(), in.action().end());
  reward_.assign(in.reward().begin(), in.reward().end());
  done_.assign(in.done().begin(), in.done().end());
  size_ = n;
  next_ = in.next();
  added_ = in.added();
}

}  // namespace uavmec::rl
