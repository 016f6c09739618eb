#include "rollout_worker/position_exchange.h"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "base/clock.h"

namespace uavmec::worker {
namespace {

// A wait is sliced so that the stop check runs this often.
constexpr std::int64_t kWaitSliceNs = 50'000'000;
// While a gather waits, this worker's state is sent again this often, so a peer that lost it
// (e.g. it matched late) still gets it.
constexpr std::int64_t kRepublishNs = 100'000'000;
// Episodes remembered as played: their states, late or repeated, are stale.
constexpr size_t kPlayedMemory = 8;

}  // namespace

void PendingStates::Reserve(size_t capacity, size_t width) {
  entries_.assign(capacity, Entry{});
  for (Entry& e : entries_) e.positions.resize(width);
}

void PendingStates::Put(const SlotKey& key, const double* positions, size_t n) {
  Entry* slot = nullptr;
  for (Entry& e : entries_) {
    if (e.used && e.key == key) slot = &e;
  }
  for (Entry& e : entries_) {
    if (!slot && !e.used) slot = &e;
  }
  if (!slot) slot = Oldest();
  slot->used = true;
  slot->key = key;
  std::copy(positions, positions + std::min(n, slot->positions.size()), slot->positions.begin());
}

const std::vector<double>* PendingStates::Find(const SlotKey& key) const {
  for (const Entry& e : entries_) {
    if (e.used && e.key == key) return &e.positions;
  }
  return nullptr;
}

void PendingStates::EraseThrough(const SlotKey& key) {
  EraseIf([&](const SlotKey& k) { return k <= key; });
}

bool PendingStates::empty() const {
  return std::none_of(entries_.begin(), entries_.end(), [](const Entry& e) { return e.used; });
}

PendingStates::Entry* PendingStates::Oldest() {
  Entry* oldest = &entries_.front();
  for (Entry& e : entries_) {
    if (e.key < oldest->key) oldest = &e;
  }
  return oldest;
}

PositionExchange::PositionExchange(const sim::SimParams& params, int uav, int replicas,
                                   std::int64_t peer_timeout_ns, StateLink* link,
                                   std::function<void()> while_waiting)
    : num_uavs_(params.num_uavs),
      uav_(uav),
      replicas_(replicas),
      peer_timeout_ns_(peer_timeout_ns),
      link_(link),
      while_waiting_(std::move(while_waiting)),
      peers_(params.num_uavs),
      have_(params.num_uavs, 0) {
  for (int u = 0; u < num_uavs_; ++u) {
    peers_[u].centre = sim::SubAreaBounds(params, u).Centre();
    peers_[u].pending.Reserve(2 * (params.slots + 1), 2 * replicas_);
    peers_[u].last.reserve(2 * replicas_);
  }
}

void PositionExchange::BeginEpisode(std::uint32_t episode) {
  episode_ = episode;
  needed_slot_ = 0;
}

void PositionExchange::EndEpisode() {
  played_.push_back(episode_);
  if (played_.size() > kPlayedMemory) played_.pop_front();
}

void PositionExchange::Publish(std::uint32_t slot, const std::vector<double>& own) {
  own_ = own;
  own_slot_ = slot;
  link_->Send(episode_, slot, own_);
}

bool PositionExchange::IsPlayed(std::uint32_t episode) const {
  return std::find(played_.begin(), played_.end(), episode) != played_.end();
}

bool PositionExchange::IsStale(const SlotKey& key) const {
  if (key.first == episode_) return key.second < needed_slot_;
  return IsPlayed(key.first);
}

void PositionExchange::Drain() {
  link_->Receive([this](const PeerState& s) {
    if (s.uav == uav_ || s.uav < 0 || s.uav >= num_uavs_) return;
    const SlotKey key{s.episode, s.slot};
    if (IsStale(key)) return;
    peers_[s.uav].pending.Put(key, s.positions, 2 * static_cast<size_t>(replicas_));
  });
}

void PositionExchange::Set(int u, const double* positions, double* all_pos) const {
  std::copy(positions, positions + 2 * replicas_, all_pos + static_cast<size_t>(u) * replicas_ * 2);
}

bool PositionExchange::Gather(std::uint32_t slot, double* all_pos) {
  needed_slot_ = slot;
  const SlotKey want{episode_, slot};
  std::fill(have_.begin(), have_.end(), 0);
  have_[uav_] = 1;
  int missing = num_uavs_ - 1;
  // What arrived for earlier slots (late or repeated) must not pass for a newer state below.
  for (Peer& peer : peers_) {
    peer.pending.EraseIf([this](const SlotKey& key) { return IsStale(key); });
  }
  const std::int64_t deadline = MonotonicNs() + peer_timeout_ns_;
  std::int64_t next_publish = MonotonicNs() + kRepublishNs;
  for (;;) {
    Drain();
    for (int u = 0; u < num_uavs_; ++u) {
      if (have_[u]) continue;
      Peer& peer = peers_[u];
      if (const std::vector<double>* positions = peer.pending.Find(want)) {
        peer.last.assign(positions->begin(), positions->end());
        Set(u, peer.last.data(), all_pos);
        peer.pending.EraseThrough(want);
        have_[u] = 1;
        --missing;
      }
    }
    if (missing == 0) return true;
    if (while_waiting_) while_waiting_();
    bool expired = MonotonicNs() >= deadline;
    if (!expired) {
      // States arrive in order per writer, so a usable newer one means ours will never come.
      expired = true;
      for (int u = 0; u < num_uavs_; ++u) {
        if (!have_[u] && peers_[u].pending.empty()) expired = false;
      }
    }
    if (expired) break;
    if (MonotonicNs() >= next_publish && own_slot_ == slot && !own_.empty()) {
      link_->Send(episode_, slot, own_);
      next_publish = MonotonicNs() + kRepublishNs;
    }
    // Clamped at 0: time has passed since the deadline check.
    link_->WaitForData(
        std::max<std::int64_t>(0, std::min<std::int64_t>(kWaitSliceNs, deadline - MonotonicNs())));
  }
  for (int u = 0; u < num_uavs_; ++u) {
    if (have_[u]) continue;
    ++timeouts_;
    Peer& peer = peers_[u];
    if (slot == 0 || peer.last.empty()) {
      // A new episode starts anew: the previous episode's position says nothing.
      peer.last.assign(2 * replicas_, 0.0);
      for (int r = 0; r < replicas_; ++r) {
        peer.last[2 * r] = peer.centre[0];
        peer.last[2 * r + 1] = peer.centre[1];
      }
    }
    Set(u, peer.last.data(), all_pos);
    if (timeout_logged_.insert(u).second) {
      spdlog::warn(
          "no UavState from uav {} for episode {} slot {}; using its last known position (logged "
          "once)",
          u, episode_, slot);
    }
  }
  return false;
}

std::int64_t PositionExchange::LeaderEpisode(std::int64_t own) {
  const std::int64_t deadline = MonotonicNs() + peer_timeout_ns_;
  for (;;) {
    Drain();
    const auto next = peers_[0].pending.FirstWhere(
        [this](const SlotKey& key) { return key.second == 0 && !IsPlayed(key.first); });
    if (next) return next->first;
    if (while_waiting_) while_waiting_();
    if (MonotonicNs() >= deadline) return own;
    link_->WaitForData(std::min<std::int64_t>(kWaitSliceNs, deadline - MonotonicNs()));
  }
}

}  // namespace uavmec::worker
