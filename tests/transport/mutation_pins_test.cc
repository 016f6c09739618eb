// Inbound rules at their edges: a constant observation feature (variance exactly 0) is a valid
// weight normaliser, a trajectory's fallback count cannot exceed its steps, its episode returns
// are summed per replica from the slot-major rewards, a run name is 1 to 64 characters, and a
// string longer than its char array is cut inside it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "test_util.h"
#include "transport/convert.h"
#include "transport/qos.h"
#include "transport/validate.h"

namespace uavmec::transport {
namespace {

using testing::SmallDims;
using testing::TrajectoryData;
using testing::WeightsData;

// The learner's running variance of a feature that never changes (a padded slot, a presence flag
// that is always 1) is exactly 0: workers must take such weights; only a negative one is refused.
TEST(PolicyWeightsEdges, ZeroObservationVarianceIsAccepted) {
  WeightsData w(SmallDims(), 1, 3);
  for (float& v : w.obs_var) v = 0.0f;
  const SampleCheck c = CheckPolicyWeights(w.sample, SmallDims());
  EXPECT_TRUE(c.ok()) << c.message();
  w.obs_var[2] = -1e-30f;
  EXPECT_EQ(CheckPolicyWeights(w.sample, SmallDims()).cause(), RejectCause::kRange);
}

// fallback_slots counts slots of this trajectory, so the learner reads at most steps of them
// (3 replicas x 4 slots = 12) whatever a sender claims; a count within that is kept as sent.
TEST(TrajectoryEdges, FallbackSlotsAreCappedAtTheTrajectorysSteps) {
  const RunDims dims = SmallDims();
  TrajectoryData data(dims);
  data.sample.fallback_slots = 5;
  EXPECT_EQ(ToTrajectory(data.sample, static_cast<int>(dims.slots)).fallback_slots, 5);
  data.sample.fallback_slots = 12;
  EXPECT_EQ(ToTrajectory(data.sample, static_cast<int>(dims.slots)).fallback_slots, 12);
  data.sample.fallback_slots = 4000000000u;
  EXPECT_EQ(ToTrajectory(data.sample, static_cast<int>(dims.slots)).fallback_slots, 12);
}

// An allocation is a point of the simplex to within 1e-3 (float rounding of a renormalised
// Dirichlet sample): off by 5e-4 it is taken, off by 0.01 or 0.05 it is refused, naming a2.
TEST(TrajectoryEdges, AllocationsMustSumToOneWithin1e3) {
  const RunDims dims = SmallDims();
  // Above and below 1: a point whose mass falls short is as far off the simplex as one over it.
  for (const double off : {5e-4, -5e-4, 1e-2, -1e-2, 5e-2, -5e-2}) {
    TrajectoryData data(dims);
    ASSERT_GT(data.a2[dims.alloc_dim], 0.1f);
    data.a2[dims.alloc_dim] += static_cast<float>(off);  // step 1's first component
    const SampleCheck c = CheckTrajectory(data.sample, dims);
    if (std::abs(off) < 1e-3) {
      EXPECT_TRUE(c.ok()) << off << ": " << c.message();
    } else {
      EXPECT_EQ(c.cause(), RejectCause::kRange) << off;
      EXPECT_NE(c.message().find("a2"), std::string::npos) << c.message();
    }
  }
}

// Every point of the sequence is checked, the last one too.
TEST(TrajectoryEdges, TheLastAllocationPointIsCheckedToo) {
  const RunDims dims = SmallDims();
  TrajectoryData data(dims);
  const std::size_t last = data.a2.size() - dims.alloc_dim;
  data.a2[last] += 0.05f;
  const SampleCheck c = CheckTrajectory(data.sample, dims);
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_NE(c.message().find("a2"), std::string::npos) << c.message();
}

// The learner recomputes each episode's extrinsic return from the rewards, which are slot-major
// (slot t of replica r at t x replicas + r). Rewards 10 t + r over 4 slots and 3 replicas:
// replica r's return is 10 (0 + 1 + 2 + 3) + 4 r = 60, 64, 68.
TEST(TrajectoryEdges, EpisodeReturnsSumEachReplicasOwnSlots) {
  const RunDims dims = SmallDims();
  ASSERT_EQ(dims.slots, 4u);
  ASSERT_EQ(dims.replicas, 3u);
  TrajectoryData data(dims);
  for (uint32_t t = 0; t < dims.slots; ++t) {
    for (uint32_t r = 0; r < dims.replicas; ++r) {
      data.reward[t * dims.replicas + r] = static_cast<float>(10 * t + r);
    }
  }
  const rl::Trajectory got = ToTrajectory(data.sample, static_cast<int>(dims.slots));
  for (int r = 0; r < 3; ++r) {
    EXPECT_EQ(got.episode[r * rl::kNumEpisodeFields + rl::kExtrinsicReturn], 60.0f + 4 * r) << r;
  }
}

// A run name is the DDS partition: 1 to 64 letters, digits, '_', '-' or '.'. 64 characters are
// a name, 65 and the empty string are not, nor a name with a space or a '/' in it.
TEST(RunNames, OneToSixtyFourCharactersOfTheAllowedSet) {
  EXPECT_TRUE(IsValidPartitionName(std::string(64, 'a')));
  EXPECT_TRUE(IsValidPartitionName("a"));
  EXPECT_TRUE(IsValidPartitionName("Run_1-b.2"));
  EXPECT_FALSE(IsValidPartitionName(std::string(65, 'a')));
  EXPECT_FALSE(IsValidPartitionName(""));
  EXPECT_FALSE(IsValidPartitionName("a b"));
  EXPECT_FALSE(IsValidPartitionName("a/b"));
  EXPECT_NO_THROW(PartitionQos(std::string(64, 'z')));
  EXPECT_THROW(PartitionQos(std::string(65, 'z')), std::invalid_argument);
}

// Every text field of a sample is a fixed char array (run_id, process_id, waiting_for, ...), and
// a learner's "waiting for" line can be longer than its array: it is cut to size - 1
// characters and terminated inside the array, leaving the next byte (the next field) alone.
TEST(SampleStrings, ALongStringIsCutInsideItsArray) {
  char buf[8];
  std::memset(buf, 'x', sizeof buf);
  CopyString(buf, 4, "abcdef");
  EXPECT_STREQ(buf, "abc");
  EXPECT_EQ(buf[4], 'x');
  CopyString(buf, 4, "abc");
  EXPECT_STREQ(buf, "abc");
  CopyString(buf, 4, "");
  EXPECT_STREQ(buf, "");
  EXPECT_EQ(buf[4], 'x');
}

}  // namespace
}  // namespace uavmec::transport
