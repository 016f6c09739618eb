// The lockstep position exchange of one worker with the other workers of its world: at the start
// of every slot each worker sends its UAV's positions (all replicas) and gathers every peer's,
// so that each sub-area sees the others as the in-process world does (docs/architecture.md,
// "The lockstep"). It knows no DDS: a StateLink carries the states (DdsStateLink over UavState
// in the worker, a fake in the unit tests).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "sim/layout.h"
#include "sim/params.h"

namespace uavmec::worker {

// One received state: the positions of `uav`'s replicas at the start of `slot` of the batch whose
// replica 0 plays episode id `episode`. The link has validated it (finite, inside the sender's
// sub-area, from the sender's own writer) and `positions` holds 2 x replicas values (x, y, ...).
struct PeerState {
  int uav = 0;
  std::uint32_t episode = 0, slot = 0;
  const double* positions = nullptr;
};

class StateLink {
 public:
  virtual ~StateLink() = default;
  // Sends this worker's positions at `slot` of `episode`.
  virtual void Send(std::uint32_t episode, std::uint32_t slot,
                    const std::vector<double>& positions) = 0;
  // Calls on_state for every peer state that arrived since the last call.
  virtual void Receive(const std::function<void(const PeerState&)>& on_state) = 0;
  // Blocks until a state may have arrived, at most timeout_ns.
  virtual void WaitForData(std::int64_t timeout_ns) = 0;
  // Before the first batch: lets the world's `peers` other workers appear (a volatile topic loses
  // what is written before its reader matched; the lockstep recovers if they are late).
  virtual void WaitForPeers(std::uint32_t /*peers*/) {}
};

// One episode batch's slot position (episode id of replica 0, slot), ordered as played.
using SlotKey = std::pair<std::uint32_t, std::uint32_t>;

// One peer's received states that are not used yet, in a pool sized once: a message costs a copy,
// not an allocation. A peer runs ahead by one slot at most while it waits for us, so the pool
// (two episodes' slots) only fills when a peer moved on without us; then the oldest go.
class PendingStates {
 public:
  void Reserve(size_t capacity, size_t width);
  // Keeps the state `key` (n positions; n is the width the run's dimensions checked).
  void Put(const SlotKey& key, const double* positions, size_t n);
  const std::vector<double>* Find(const SlotKey& key) const;
  // Drops every state at or before `key`.
  void EraseThrough(const SlotKey& key);
  template <typename Pred>
  void EraseIf(Pred pred) {
    for (Entry& e : entries_) {
      if (e.used && pred(e.key)) e.used = false;
    }
  }
  // The smallest key that satisfies pred, if any.
  template <typename Pred>
  std::optional<SlotKey> FirstWhere(Pred pred) const {
    std::optional<SlotKey> best;
    for (const Entry& e : entries_) {
      if (e.used && pred(e.key) && (!best || e.key < *best)) best = e.key;
    }
    return best;
  }
  bool empty() const;

 private:
  struct Entry {
    bool used = false;
    SlotKey key{};
    std::vector<double> positions;
  };
  Entry* Oldest();
  std::vector<Entry> entries_;
};

class PositionExchange {
 public:
  // `link` must outlive this. `peer_timeout_ns` is run.peer_timeout_s; `while_waiting` is called
  // at least every 50 ms of a wait (the worker's stop check).
  PositionExchange(const sim::SimParams& params, int uav, int replicas,
                   std::int64_t peer_timeout_ns, StateLink* link,
                   std::function<void()> while_waiting);

  // The batch whose replica 0 plays `episode` starts: states of earlier slots of it, and of
  // episodes already played, are stale from now on.
  void BeginEpisode(std::uint32_t episode);
  // The batch ended: its states (late or repeated) are stale.
  void EndEpisode();
  // Sends this UAV's positions (2 x replicas values) at the start of `slot`.
  void Publish(std::uint32_t slot, const std::vector<double>& own);
  // Fills all_pos ([uav][replica][x, y]; this UAV's entries untouched) with every peer's positions
  // at the start of `slot` of the current episode. A peer that sends nothing within the peer
  // timeout, or whose newer states show it moved past this slot, keeps its last known position
  // (its sub-area's centre at slot 0) and counts a timeout. Returns false if any peer fell back.
  bool Gather(std::uint32_t slot, double* all_pos);
  // Async mode: the episode uav 0 of this world announces at slot 0 of its next batch, or `own`
  // if it says nothing within the peer timeout.
  std::int64_t LeaderEpisode(std::int64_t own);

  // Peer waits that fell back on a last known position, over the worker's life.
  std::int64_t timeouts() const { return timeouts_; }

 private:
  struct Peer {
    sim::Point centre{};       // the sub-area's centre: the position of a peer never heard
    PendingStates pending;     // received, not yet used
    std::vector<double> last;  // positions used at the last gather
  };
  void Drain();
  bool IsPlayed(std::uint32_t episode) const;
  bool IsStale(const SlotKey& key) const;
  void Set(int u, const double* positions, double* all_pos) const;

  const int num_uavs_, uav_, replicas_;
  const std::int64_t peer_timeout_ns_;
  StateLink* link_;
  std::function<void()> while_waiting_;
  std::vector<Peer> peers_;
  std::vector<char> have_;   // Gather's "heard from peer u this slot"
  std::vector<double> own_;  // the last positions published, sent again while a gather waits
  std::uint32_t episode_ = 0, needed_slot_ = 0, own_slot_ = 0;
  std::deque<std::uint32_t> played_;  // the last few episode ids played (their states are stale)
  std::int64_t timeouts_ = 0;
  std::set<int> timeout_logged_;
};

}  // namespace uavmec::worker
