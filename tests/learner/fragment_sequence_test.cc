// The learner's per-sender fragment accounting: duplicates among the recent numbers, and the
// missing count's moves as numbers skip ahead and late ones fill the gaps.
#include "learner/fragment_sequence.h"

#include <gtest/gtest.h>

namespace uavmec::learner {
namespace {

TEST(FragmentSequence, InOrderNumbersMissNothing) {
  FragmentSequence s;
  for (std::uint32_t q = 0; q < 5; ++q) {
    EXPECT_FALSE(s.Seen(q));
    EXPECT_EQ(s.Take(q), 0) << q;
    EXPECT_TRUE(s.Seen(q));
  }
}

// 0, 3 (1 and 2 missing: +2), 1 (late: -1), 2 (late: -1), 6 (4 and 5: +2), 5 (-1).
TEST(FragmentSequence, SkipsCountTheMissingAndLateOnesFillThem) {
  FragmentSequence s;
  EXPECT_EQ(s.Take(0), 0);
  EXPECT_EQ(s.Take(3), 2);
  EXPECT_EQ(s.Take(1), -1);
  EXPECT_EQ(s.Take(2), -1);
  EXPECT_EQ(s.Take(6), 2);
  EXPECT_EQ(s.Take(5), -1);
  EXPECT_EQ(s.Take(7), 0);  // the highest so far is 6, not 5
}

// A sender's first number may be any: a learner that starts late misses nothing it could know.
TEST(FragmentSequence, TheFirstNumberIsNeverAGap) {
  FragmentSequence s;
  EXPECT_EQ(s.Take(40), 0);
  EXPECT_EQ(s.Take(41), 0);
}

TEST(FragmentSequence, RemembersTheLastThirtyTwoNumbers) {
  FragmentSequence s;
  for (std::uint32_t q = 0; q < 40; ++q) s.Take(q);
  for (std::uint32_t q = 0; q < 8; ++q) EXPECT_FALSE(s.Seen(q)) << q;
  for (std::uint32_t q = 8; q < 40; ++q) EXPECT_TRUE(s.Seen(q)) << q;
}

}  // namespace
}  // namespace uavmec::learner
