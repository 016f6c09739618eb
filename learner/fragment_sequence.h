// The fragment sequence numbers of one sender (a worker's DDS writer) as the learner receives
// them: which recent ones arrived already (a worker re-sends its last batch or two when the
// learner says it misses them, so a repeat is told apart by its number, not by its order), and
// how the count of fragments that never arrived moves. A restarted worker is a new writer and
// starts again at 0 with a new FragmentSequence.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>

namespace uavmec::learner {

class FragmentSequence {
 public:
  static constexpr std::size_t kRecent = 32;  // numbers remembered for duplicate detection

  // The highest number taken, -1 before the first.
  std::int64_t last() const { return last_; }

  bool Seen(std::uint32_t seq) const {
    return std::find(recent_.begin(), recent_.end(), seq) != recent_.end();
  }

  // Takes a number not Seen and returns how the sender's missing count changes: +k when it skips
  // k numbers past the highest so far, -1 when it is a late one filling such a gap, 0 in order.
  std::int64_t Take(std::uint32_t seq) {
    const std::int64_t s = seq;
    std::int64_t change = 0;
    if (last_ >= 0 && s > last_) change = s - last_ - 1;
    if (s < last_) change = -1;
    last_ = std::max(last_, s);
    recent_.push_back(seq);
    if (recent_.size() > kRecent) recent_.pop_front();
    return change;
  }

 private:
  std::int64_t last_ = -1;
  std::deque<std::uint32_t> recent_;
};

}  // namespace uavmec::learner
