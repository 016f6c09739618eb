// Which learner a worker follows and which weights it holds, with plain values.
#include "rollout_worker/weights_follower.h"

#include <gtest/gtest.h>

#include <set>

namespace uavmec::worker {
namespace {

rl::ActorWeights W(std::int64_t version, float marker = 0) {
  rl::ActorWeights w;
  w.version = version;
  w.flight = {marker};
  return w;
}

TEST(WeightsFollower, KeepsTheFollowedLearnersNewestVersions) {
  WeightsFollower f(0xA, {"learner@a:1", -1});
  EXPECT_FALSE(f.Newest());
  for (int v : {0, 1, 2, 3}) f.Offer(0xA, W(v));
  EXPECT_EQ(*f.Newest(), 3);
  EXPECT_FALSE(f.FirstAtLeast(4));
  EXPECT_EQ(*f.FirstAtLeast(0), 1) << "version 0 fell out: kKeptVersions is 3";
  EXPECT_EQ(*f.FirstAtLeast(2), 2);
  f.Offer(0xA, W(2, 7.0f));  // a repeat replaces the held one
  EXPECT_EQ(f.Weights(2).flight[0], 7.0f);
  f.Discard(3);
  EXPECT_EQ(*f.Newest(), 2);
}

TEST(WeightsFollower, AnotherLearnersWeightsWaitAsideUntilTheFollowedOneIsGone) {
  WeightsFollower f(0xA, {"learner@a:1", -1});
  f.Offer(0xA, W(5));
  f.Offer(0xB, W(2));
  f.Offer(0xB, W(4, 1.0f));
  f.Offer(0xB, W(3));  // older than the newest aside: ignored
  EXPECT_EQ(*f.Newest(), 5) << "B's weights are not held while A is followed";
  std::set<std::uint64_t> alive = {0xA, 0xB};
  auto is_alive = [&](std::uint64_t i) { return alive.count(i) > 0; };
  EXPECT_FALSE(f.SwitchIfGone(is_alive)) << "A is alive";
  alive.erase(0xA);
  EXPECT_FALSE(f.SwitchIfGone(is_alive)) << "B's RunInfo was never accepted";
  f.Accept(0xB, {"learner@b:2", 4});
  alive.erase(0xB);
  EXPECT_FALSE(f.SwitchIfGone(is_alive)) << "B is not alive either";
  alive.insert(0xB);
  const auto left = f.SwitchIfGone(is_alive);
  ASSERT_TRUE(left);
  EXPECT_EQ(*left, 0xAu);
  EXPECT_EQ(f.followed(), 0xBu);
  EXPECT_EQ(f.learner(0xB).resumed_version, 4);
  EXPECT_EQ(*f.Newest(), 4) << "B's newest replaces what A sent";
  EXPECT_EQ(f.Weights(4).flight[0], 1.0f);
  EXPECT_FALSE(f.FirstAtLeast(5));
  // From now on B's weights are held and A's would wait aside.
  f.Offer(0xB, W(6));
  f.Offer(0xA, W(9));
  EXPECT_EQ(*f.Newest(), 6);
}

TEST(WeightsFollower, ALearnerWithoutWeightsIsNotSwitchedTo) {
  WeightsFollower f(0xA, {"learner@a:1", -1});
  f.Accept(0xB, {"learner@b:2", -1});
  EXPECT_FALSE(f.SwitchIfGone([](std::uint64_t i) { return i == 0xB; }));
  EXPECT_EQ(f.followed(), 0xAu);
}

}  // namespace
}  // namespace uavmec::worker
