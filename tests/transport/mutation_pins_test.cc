// Inbound rules at their edges: a constant observation feature (variance exactly 0) is a valid
// weight normaliser, and a trajectory's fallback count cannot exceed its steps.
#include <gtest/gtest.h>

#include "test_util.h"
#include "transport/convert.h"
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

}  // namespace
}  // namespace uavmec::transport
