// Inbound rules at their edges: a constant observation feature (variance exactly 0) is a valid
// weight normaliser, and a trajectory's fallback count cannot exceed its steps.
#include <gtest/gtest.h>

#include <string>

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

// An allocation is a point of the simplex to within 1e-3 (float rounding of a renormalised
// Dirichlet sample): off by 5e-4 it is taken, off by 0.01 or 0.05 it is refused, naming a2.
TEST(TrajectoryEdges, AllocationsMustSumToOneWithin1e3) {
  const RunDims dims = SmallDims();
  for (const double off : {5e-4, 1e-2, 5e-2}) {
    TrajectoryData data(dims);
    data.a2[dims.alloc_dim] += static_cast<float>(off);  // step 1's first component
    const SampleCheck c = CheckTrajectory(data.sample, dims);
    if (off < 1e-3) {
      EXPECT_TRUE(c.ok()) << off << ": " << c.message();
    } else {
      EXPECT_EQ(c.cause(), RejectCause::kRange) << off;
      EXPECT_NE(c.message().find("a2"), std::string::npos) << c.message();
    }
  }
}

}  // namespace
}  // namespace uavmec::transport
