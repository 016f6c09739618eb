// The position exchange without DDS: workers of one world on an in-memory link.
#include "rollout_worker/position_exchange.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "config/config.h"

namespace uavmec::worker {
namespace {

// Every sent state reaches every other member's inbox, in order; `mute` drops a sender's.
struct Bus {
  struct Message {
    int from;
    std::uint32_t episode, slot;
    std::vector<double> positions;
  };
  std::vector<std::vector<Message>> inbox;
  std::vector<bool> mute;
  explicit Bus(int n) : inbox(n), mute(n, false) {}
};

class FakeLink : public StateLink {
 public:
  FakeLink(Bus* bus, int uav) : bus_(bus), uav_(uav) {}
  void Send(std::uint32_t episode, std::uint32_t slot,
            const std::vector<double>& positions) override {
    ++sent;
    if (bus_->mute[uav_]) return;
    for (size_t u = 0; u < bus_->inbox.size(); ++u) {
      if (static_cast<int>(u) != uav_) bus_->inbox[u].push_back({uav_, episode, slot, positions});
    }
  }
  void Receive(const std::function<void(const PeerState&)>& on_state) override {
    auto messages = std::move(bus_->inbox[uav_]);
    bus_->inbox[uav_].clear();
    for (const auto& m : messages)
      on_state(PeerState{m.from, m.episode, m.slot, m.positions.data()});
  }
  void WaitForData(std::int64_t) override {}
  int sent = 0;

 private:
  Bus* bus_;
  int uav_;
};

constexpr int kReplicas = 2;
constexpr std::int64_t kTimeoutNs = 20'000'000;  // 20 ms

sim::SimParams Params() { return config::ToSimParams(config::DefaultConfig()); }  // 4 UAVs

// Positions of uav u at `slot`, distinct per uav, replica and slot.
std::vector<double> Own(int u, std::uint32_t slot) {
  std::vector<double> p(2 * kReplicas);
  for (int r = 0; r < kReplicas; ++r) {
    p[2 * r] = 100.0 * u + 10.0 * r + slot;
    p[2 * r + 1] = 1000.0 + 100.0 * u + 10.0 * r + slot;
  }
  return p;
}

double X(const std::vector<double>& all, int u, int r) { return all[(u * kReplicas + r) * 2]; }
double Y(const std::vector<double>& all, int u, int r) { return all[(u * kReplicas + r) * 2 + 1]; }

struct World {
  sim::SimParams params = Params();
  Bus bus{params.num_uavs};
  std::vector<std::unique_ptr<FakeLink>> links;
  std::vector<std::unique_ptr<PositionExchange>> ex;
  World() {
    for (int u = 0; u < params.num_uavs; ++u) {
      links.push_back(std::make_unique<FakeLink>(&bus, u));
      ex.push_back(std::make_unique<PositionExchange>(params, u, kReplicas, kTimeoutNs,
                                                      links.back().get(), nullptr));
    }
  }
  std::vector<double> AllPositions() const {
    return std::vector<double>(static_cast<size_t>(params.num_uavs) * kReplicas * 2, -1.0);
  }
};

TEST(PositionExchange, LockstepGathersEveryPeersPositionsOfTheSlot) {
  World w;
  for (auto& e : w.ex) e->BeginEpisode(64);
  for (std::uint32_t slot = 0; slot < 3; ++slot) {
    for (int u = 0; u < 4; ++u) w.ex[u]->Publish(slot, Own(u, slot));
    for (int u = 0; u < 4; ++u) {
      auto all = w.AllPositions();
      EXPECT_TRUE(w.ex[u]->Gather(slot, all.data()));
      for (int p = 0; p < 4; ++p) {
        for (int r = 0; r < kReplicas; ++r) {
          if (p == u) {
            EXPECT_EQ(X(all, p, r), -1.0);  // its own entries are the caller's
          } else {
            EXPECT_EQ(X(all, p, r), 100.0 * p + 10.0 * r + slot);
            EXPECT_EQ(Y(all, p, r), 1000.0 + 100.0 * p + 10.0 * r + slot);
          }
        }
      }
    }
  }
  for (auto& e : w.ex) EXPECT_EQ(e->timeouts(), 0);
}

TEST(PositionExchange, ASilentPeerFallsBackToItsCentreThenItsLastPosition) {
  World w;
  for (auto& e : w.ex) e->BeginEpisode(0);
  w.bus.mute[2] = true;  // uav 2 never gets through
  for (int u = 0; u < 4; ++u) w.ex[u]->Publish(0, Own(u, 0));
  auto all = w.AllPositions();
  EXPECT_FALSE(w.ex[0]->Gather(0, all.data()));
  EXPECT_EQ(w.ex[0]->timeouts(), 1);
  const sim::Point centre = sim::SubAreaBounds(w.params, 2).Centre();
  for (int r = 0; r < kReplicas; ++r) {
    EXPECT_EQ(X(all, 2, r), centre[0]);
    EXPECT_EQ(Y(all, 2, r), centre[1]);
    EXPECT_EQ(X(all, 1, r), 100.0 + 10.0 * r);  // the others arrived
  }
  // Slot 1: uav 2 speaks again, then goes quiet at slot 2: its slot-1 position stands in.
  w.bus.mute[2] = false;
  for (int u = 0; u < 4; ++u) w.ex[u]->Publish(1, Own(u, 1));
  EXPECT_TRUE(w.ex[0]->Gather(1, all.data()));
  w.bus.mute[2] = true;
  for (int u = 0; u < 4; ++u) w.ex[u]->Publish(2, Own(u, 2));
  EXPECT_FALSE(w.ex[0]->Gather(2, all.data()));
  EXPECT_EQ(w.ex[0]->timeouts(), 2);
  for (int r = 0; r < kReplicas; ++r) EXPECT_EQ(X(all, 2, r), 200.0 + 10.0 * r + 1);
}

// A new episode starts every UAV afresh at its sub-area's centre: a peer silent at slot 0 of the
// next episode stands in at its centre, not where it was at the end of the previous one.
TEST(PositionExchange, ASilentPeerAtTheNextEpisodesFirstSlotIsAtItsCentre) {
  World w;
  for (auto& e : w.ex) e->BeginEpisode(0);
  for (std::uint32_t slot = 0; slot < 2; ++slot) {
    for (int u = 0; u < 4; ++u) w.ex[u]->Publish(slot, Own(u, slot));
    auto all = w.AllPositions();
    ASSERT_TRUE(w.ex[0]->Gather(slot, all.data()));
    ASSERT_EQ(X(all, 2, 0), 200.0 + slot);  // uav 2 heard at slots 0 and 1
  }
  for (auto& e : w.ex) e->EndEpisode();
  for (auto& e : w.ex) e->BeginEpisode(2);
  w.bus.mute[2] = true;
  for (int u = 0; u < 4; ++u) w.ex[u]->Publish(0, Own(u, 0));
  auto all = w.AllPositions();
  EXPECT_FALSE(w.ex[0]->Gather(0, all.data()));
  EXPECT_EQ(w.ex[0]->timeouts(), 1);
  const sim::Point centre = sim::SubAreaBounds(w.params, 2).Centre();
  for (int r = 0; r < kReplicas; ++r) {
    EXPECT_EQ(X(all, 2, r), centre[0]) << r;
    EXPECT_EQ(Y(all, 2, r), centre[1]) << r;
  }
}

TEST(PositionExchange, APeerAheadOfThisSlotEndsTheWaitAtOnceAndLateStatesAreIgnored) {
  World w;
  for (auto& e : w.ex) e->BeginEpisode(0);
  for (int u = 0; u < 4; ++u) w.ex[u]->Publish(0, Own(u, 0));
  auto all = w.AllPositions();
  ASSERT_TRUE(w.ex[0]->Gather(0, all.data()));
  // uav 3's slot-1 state is lost; it already sent slot 2: uav 0 cannot get slot 1 any more.
  for (int u = 0; u < 3; ++u) w.ex[u]->Publish(1, Own(u, 1));
  w.ex[3]->Publish(2, Own(3, 2));
  EXPECT_FALSE(w.ex[0]->Gather(1, all.data()));
  EXPECT_EQ(w.ex[0]->timeouts(), 1);
  EXPECT_EQ(X(all, 3, 0), 300.0);  // its slot-0 position
  // Slot 2 is then taken from what is pending; a repeat of slot 1 arriving late is stale.
  for (int u = 0; u < 3; ++u) w.ex[u]->Publish(2, Own(u, 2));
  w.ex[3]->Publish(1, Own(3, 1));
  EXPECT_TRUE(w.ex[0]->Gather(2, all.data()));
  EXPECT_EQ(X(all, 3, 0), 302.0);
}

TEST(PositionExchange, StatesOfAnEpisodeAlreadyPlayedAreStale) {
  World w;
  for (auto& e : w.ex) e->BeginEpisode(8);
  for (int u = 0; u < 4; ++u) w.ex[u]->Publish(0, Own(u, 0));
  auto all = w.AllPositions();
  ASSERT_TRUE(w.ex[0]->Gather(0, all.data()));
  w.ex[0]->EndEpisode();
  // A peer repeats episode 8's slot 0 while uav 0 starts episode 16: it must not be used.
  w.ex[0]->BeginEpisode(16);
  for (int u = 1; u < 4; ++u) w.ex[u]->Publish(0, Own(u, 0));  // still episode 8
  EXPECT_FALSE(w.ex[0]->Gather(0, all.data()));
  EXPECT_EQ(w.ex[0]->timeouts(), 3);
}

TEST(PositionExchange, TheLeadersNextEpisodeIsTakenAndOtherwiseOwnAfterTheTimeout) {
  World w;
  for (auto& e : w.ex) e->BeginEpisode(128);
  EXPECT_EQ(w.ex[3]->LeaderEpisode(99), 99) << "nothing from the leader yet";
  w.ex[0]->Publish(0, Own(0, 0));
  EXPECT_EQ(w.ex[1]->LeaderEpisode(7), 128);
  EXPECT_EQ(w.ex[2]->LeaderEpisode(7), 128);
  // Once 128 is played, its slot-0 announcement no longer names the next episode.
  w.ex[3]->BeginEpisode(128);
  w.ex[3]->EndEpisode();
  w.ex[0]->Publish(0, Own(0, 0));
  EXPECT_EQ(w.ex[3]->LeaderEpisode(99), 99);
}

TEST(PositionExchange, AWaitingGatherSendsItsStateAgain) {
  World w;
  for (auto& e : w.ex) e->BeginEpisode(0);
  w.bus.mute[1] = w.bus.mute[2] = w.bus.mute[3] = true;
  w.ex[0]->Publish(0, Own(0, 0));
  auto all = w.AllPositions();
  auto& link = *w.links[0];
  const int before = link.sent;
  EXPECT_FALSE(w.ex[0]->Gather(0, all.data()));
  // 20 ms of waiting at a 100 ms republish period: no second send yet (past the deadline the
  // wait ends before any resend, however late the thread wakes); a longer timeout sends. One
  // second for two resends leaves a loaded machine 800 ms of slack (250 ms, which needs both
  // resends on time, failed under load).
  EXPECT_EQ(link.sent, before);
  PositionExchange slow(w.params, 0, kReplicas, 1'000'000'000, &link, nullptr);
  slow.BeginEpisode(0);
  slow.Publish(0, Own(0, 0));
  const int before_slow = link.sent;
  EXPECT_FALSE(slow.Gather(0, all.data()));
  EXPECT_GE(link.sent - before_slow, 2);
}

TEST(PositionExchange, WhileWaitingRunsDuringAWait) {
  World w;
  int calls = 0;
  PositionExchange e(w.params, 0, kReplicas, kTimeoutNs, w.links[0].get(), [&] { ++calls; });
  e.BeginEpisode(0);
  auto all = w.AllPositions();
  EXPECT_FALSE(e.Gather(0, all.data()));
  EXPECT_GT(calls, 0);
}

}  // namespace
}  // namespace uavmec::worker
