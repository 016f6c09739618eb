// Validation helpers: each check must catch its fault, name the field, and pass a valid sample.
#include "transport/validate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "test_util.h"

namespace uavmec::transport {
namespace {

using testing::SmallDims;
using testing::TrajectoryData;
using testing::ValidRunInfo;
using testing::WeightsData;

bool Mentions(const SampleCheck& c, const std::string& field) {
  return c.message().find(field) != std::string::npos;
}

TEST(ValidateTest, ValidTrajectoryPasses) {
  const TrajectoryData data(SmallDims());
  const SampleCheck c = CheckTrajectory(data.sample, SmallDims());
  EXPECT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c.cause(), RejectCause::kNone);
  EXPECT_TRUE(c.message().empty());
}

TEST(ValidateTest, TrajectoryNaNIsNonFinite) {
  TrajectoryData data(SmallDims());
  data.obs[17] = std::numeric_limits<float>::quiet_NaN();
  const SampleCheck c = CheckTrajectory(data.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kNonFinite);
  EXPECT_TRUE(Mentions(c, "obs: element 17")) << c.message();

  TrajectoryData inf(SmallDims());
  inf.e_move[2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckTrajectory(inf.sample, SmallDims()).cause(), RejectCause::kNonFinite);
}

TEST(ValidateTest, TrajectoryAllocationsMustLieInsideTheSimplex) {
  // A zero component makes the Dirichlet log-prob -inf; a point that does not sum to 1 is no
  // allocation. Both are finite, so only this check stops them.
  TrajectoryData zero(SmallDims());
  zero.a2[0] = 0.0f;
  zero.a2[1] += 1.0f / SmallDims().alloc_dim;
  SampleCheck c = CheckTrajectory(zero.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_TRUE(Mentions(c, "a2: element 0 not > 0")) << c.message();
  TrajectoryData off(SmallDims());
  off.a2[SmallDims().alloc_dim] = 0.9f;  // the second point sums to far more than 1
  c = CheckTrajectory(off.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_TRUE(Mentions(c, "a2: point 1 sums to")) << c.message();
}

TEST(ValidateTest, TrajectoryShortSequenceIsDims) {
  TrajectoryData data(SmallDims());
  data.sample.a2._length -= 1;
  const SampleCheck c = CheckTrajectory(data.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kDims);
  EXPECT_TRUE(Mentions(c, "a2: length 35, expected 36")) << c.message();
}

TEST(ValidateTest, TrajectoryDimsMustMatchRunInfo) {
  TrajectoryData data(SmallDims());
  RunDims other = SmallDims();
  other.obs_dim = 6;
  const SampleCheck c = CheckTrajectory(data.sample, other);
  EXPECT_EQ(c.cause(), RejectCause::kDims);
  EXPECT_TRUE(Mentions(c, "obs_dim")) << c.message();

  other = SmallDims();
  other.slots = 5;  // steps 12 != 3 x 5
  EXPECT_TRUE(Mentions(CheckTrajectory(data.sample, other), "steps"));
}

TEST(ValidateTest, TrajectoryRangeChecks) {
  TrajectoryData data(SmallDims());
  data.sample.uav = 2;  // num_uavs is 2
  SampleCheck c = CheckTrajectory(data.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_TRUE(Mentions(c, "uav")) << c.message();

  TrajectoryData flags(SmallDims());
  flags.done[0] = 2;
  c = CheckTrajectory(flags.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_TRUE(Mentions(c, "done")) << c.message();
}

// Each observation component inside what the model can produce (bounds by hand for obs_dim 5:
// component 1 a direction in [-1, 1], the others in [0, 1]), with kObservationTolerance of slack.
TEST(ValidateTest, TrajectoryObservationsOutsideTheModelsRangeAreRefused) {
  const ObservationBounds bounds{{0, -1, 0, 0, 0}, {1, 1, 1, 1, 1}};
  TrajectoryData data(SmallDims());
  EXPECT_TRUE(CheckTrajectory(data.sample, SmallDims()).ok()) << "no bounds: not checked";
  std::fill(data.obs.begin(), data.obs.end(), 0.5f);
  data.obs[1] = -1.0f;     // a direction may be negative
  data.obs[4] = 1.00005f;  // inside the tolerance
  EXPECT_TRUE(CheckTrajectory(data.sample, SmallDims(), bounds).ok());
  data.obs[5 + 2] = -0.25f;  // row 1, component 2: a distance
  SampleCheck c = CheckTrajectory(data.sample, SmallDims(), bounds);
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_TRUE(Mentions(c, "row 1 component 2 is -0.25")) << c.message();
  data.obs[5 + 2] = 0.5f;
  data.obs[1] = -1.001f;  // past the tolerance
  c = CheckTrajectory(data.sample, SmallDims(), bounds);
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_TRUE(Mentions(c, "row 0 component 1")) << c.message();
  data.obs[1] = 1e30f;
  EXPECT_EQ(CheckTrajectory(data.sample, SmallDims(), bounds).cause(), RejectCause::kRange);
}

TEST(ValidateTest, NullBufferWithLengthIsRejected) {
  TrajectoryData data(SmallDims());
  data.sample.reward._buffer = nullptr;  // a forged sample; View() must not dereference it
  const SampleCheck c = CheckTrajectory(data.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kDims);
  EXPECT_TRUE(Mentions(c, "reward")) << c.message();
}

TEST(ValidateTest, FirstFailureWins) {
  SampleCheck c;
  c.Below("uav", 5, 4).Equal("obs_dim", 1, 2);
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_EQ(c.message(), "uav: 5 not below 4");
  EXPECT_STREQ(RejectCauseName(c.cause()), "range");
}

TEST(ValidateTest, PolicyWeightsChecks) {
  WeightsData good(SmallDims(), 1, 3);
  EXPECT_TRUE(CheckPolicyWeights(good.sample, SmallDims()).ok())
      << CheckPolicyWeights(good.sample, SmallDims()).message();

  WeightsData shape(SmallDims(), 1, 3);
  shape.alloc_shape.back() = 4;  // alloc_dim is 3
  SampleCheck c = CheckPolicyWeights(shape.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kDims);
  EXPECT_TRUE(Mentions(c, "alloc_shape")) << c.message();

  WeightsData var(SmallDims(), 1, 3);
  var.obs_var[0] = -1;
  c = CheckPolicyWeights(var.sample, SmallDims());
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_TRUE(Mentions(c, "obs_var")) << c.message();

  WeightsData nan(SmallDims(), 1, 3);
  nan.alloc_params[4] = std::nanf("");
  EXPECT_EQ(CheckPolicyWeights(nan.sample, SmallDims()).cause(), RejectCause::kNonFinite);

  // A deterministic actor's weights in a run of stochastic actors (or the reverse) are refused
  // before anything imports them.
  WeightsData other_kind(SmallDims(), 1, 3);
  other_kind.sample.actor_kind = 1;
  EXPECT_EQ(CheckPolicyWeights(other_kind.sample, SmallDims()).cause(), RejectCause::kDims);
  EXPECT_TRUE(Mentions(CheckPolicyWeights(other_kind.sample, SmallDims()), "actor_kind"));
  RunDims deterministic = SmallDims();
  deterministic.actor_kind = 1;
  EXPECT_TRUE(CheckPolicyWeights(other_kind.sample, deterministic).ok());
}

TEST(ValidateTest, RunInfoChecks) {
  const uavmec_RunInfo info = ValidRunInfo();
  EXPECT_TRUE(CheckRunInfo(info).ok()) << CheckRunInfo(info).message();

  // Workers check every PolicyWeights against these counts, so they must be real ones.
  uavmec_RunInfo no_params = info;
  no_params.alloc_params = 0;
  EXPECT_TRUE(Mentions(CheckRunInfo(no_params), "alloc_params"));
  // LearnerStatus lists missing senders in a sequence of kMaxSenders = kMaxUavs x kMaxGroups.
  uavmec_RunInfo groups = info;
  groups.groups = uavmec_kMaxGroups + 1;
  EXPECT_TRUE(Mentions(CheckRunInfo(groups), "groups"));
  groups.groups = uavmec_kMaxGroups;
  EXPECT_TRUE(CheckRunInfo(groups).ok());

  uavmec_RunInfo old = info;
  old.protocol_version = uavmec_kProtocolVersion + 1;
  EXPECT_TRUE(Mentions(CheckRunInfo(old), "protocol_version"));

  uavmec_RunInfo kind = info;
  kind.actor_kind = 1;  // deterministic (DDPG, MADDPG)
  EXPECT_TRUE(CheckRunInfo(kind).ok());
  kind.actor_kind = 2;
  EXPECT_TRUE(Mentions(CheckRunInfo(kind), "actor_kind")) << CheckRunInfo(kind).message();

  // run.sync_lag is 0 or 1 (config.cc); a learner announcing more is not one of ours.
  uavmec_RunInfo lag = info;
  lag.sync_lag = 1;
  EXPECT_TRUE(CheckRunInfo(lag).ok()) << CheckRunInfo(lag).message();
  lag.sync_lag = 2;
  EXPECT_TRUE(Mentions(CheckRunInfo(lag), "sync_lag")) << CheckRunInfo(lag).message();

  uavmec_RunInfo big = info;
  big.slots = 64;
  big.replicas = 64;  // 4096: at the bound
  EXPECT_TRUE(CheckRunInfo(big).ok());
  big.obs_dim = uavmec_kMaxObsDim + 1;
  EXPECT_EQ(CheckRunInfo(big).cause(), RejectCause::kDims);
}

// Workers and the learner check every inbound sample against these dims: each must come from its
// own RunInfo field (the two actor parameter counts differ by the flight head's log-stds).
TEST(ValidateTest, RunDimsTakeEachFieldFromItsOwnRunInfoField) {
  uavmec_RunInfo info = ValidRunInfo();
  info.actor_kind = 1;
  const RunDims d = RunDims::FromRunInfo(info);
  EXPECT_EQ(d.num_uavs, 4u);
  EXPECT_EQ(d.obs_dim, 82u);
  EXPECT_EQ(d.flight_dim, 2u);
  EXPECT_EQ(d.alloc_dim, 5u);
  EXPECT_EQ(d.slots, 30u);
  EXPECT_EQ(d.replicas, 16u);
  EXPECT_EQ(d.steps(), 480u);
  EXPECT_EQ(d.actor_kind, 1u);
  EXPECT_EQ(d.flight_params, 9794u);
  EXPECT_EQ(d.alloc_params, 9797u);
}

TEST(ValidateTest, UavStateChecks) {
  std::vector<double> positions = {1, 2, 3, 4, 5, 6};
  uavmec_UavState s{};
  s.uav = 1;
  s.replicas = 3;
  s.slot = 4;  // == slots: the final positions
  BindSequence(&s.positions, positions, uavmec_kMaxPositionFloats, "positions");
  EXPECT_TRUE(CheckUavState(s, SmallDims()).ok()) << CheckUavState(s, SmallDims()).message();
  s.slot = 5;
  EXPECT_EQ(CheckUavState(s, SmallDims()).cause(), RejectCause::kRange);
  s.slot = 0;
  positions[3] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(CheckUavState(s, SmallDims()).cause(), RejectCause::kNonFinite);
  positions[3] = 4;
  // A peer of another replica count (its positions length to match) plays other worlds: the
  // exchange would read its replica r as ours.
  s.replicas = 2;
  s.positions._length = 4;
  EXPECT_TRUE(Mentions(CheckUavState(s, SmallDims()), "replicas"))
      << CheckUavState(s, SmallDims()).message();
}

TEST(ValidateTest, ExpertSamplesChecks) {
  const RunDims dims = SmallDims();
  std::vector<float> obs(2 * dims.obs_dim, 0.5f), a1(2 * dims.flight_dim),
      a2(2 * dims.alloc_dim, 1.0f / dims.alloc_dim);
  uavmec_ExpertSamples e{};
  e.count = 2;
  e.obs_dim = dims.obs_dim;
  e.flight_dim = dims.flight_dim;
  e.alloc_dim = dims.alloc_dim;
  BindSequence(&e.obs, obs, uavmec_kMaxObsFloats, "obs");
  BindSequence(&e.a1, a1, uavmec_kMaxFlightFloats, "a1");
  BindSequence(&e.a2, a2, uavmec_kMaxAllocFloats, "a2");
  EXPECT_TRUE(CheckExpertSamples(e, dims).ok()) << CheckExpertSamples(e, dims).message();
  a1[1] = 1.5f;  // the expert acts inside [-1, 1]
  EXPECT_TRUE(Mentions(CheckExpertSamples(e, dims), "a1: element 1 outside"))
      << CheckExpertSamples(e, dims).message();
  a1[1] = 0.0f;
  a2[0] = 0.0f;  // off the open simplex
  EXPECT_EQ(CheckExpertSamples(e, dims).cause(), RejectCause::kRange);
  a2[0] = 1.0f / dims.alloc_dim;
  e.count = 3;
  EXPECT_TRUE(Mentions(CheckExpertSamples(e, dims), "obs: length 10, expected 15"));
  e.count = 0;
  EXPECT_TRUE(Mentions(CheckExpertSamples(e, dims), "count"));
}

// The counts come from RunInfo; SmallDims' actors have 68 flight and 75 alloc parameters.
TEST(ValidateTest, PolicyWeightsMustHaveRunInfosParameterCounts) {
  const WeightsData data(SmallDims(), 0, 1);
  ASSERT_EQ(data.flight_params.size(), 68u);
  ASSERT_EQ(data.alloc_params.size(), 75u);
  RunDims dims = SmallDims();
  dims.flight_params = 69;
  SampleCheck c = CheckPolicyWeights(data.sample, dims);
  EXPECT_EQ(c.cause(), RejectCause::kDims);
  EXPECT_EQ(c.message(), "flight_params: length 68, expected 69");
  dims = SmallDims();
  dims.alloc_params = 74;
  c = CheckPolicyWeights(data.sample, dims);
  EXPECT_EQ(c.cause(), RejectCause::kDims);
  EXPECT_EQ(c.message(), "alloc_params: length 75, expected 74");
  // The two counts are not interchangeable.
  dims = SmallDims();
  std::swap(dims.flight_params, dims.alloc_params);
  EXPECT_TRUE(Mentions(CheckPolicyWeights(data.sample, dims), "flight_params"));
}

TEST(ValidateTest, RunInfoNeedsParameterCountsAndGroups) {
  const uavmec_RunInfo info = ValidRunInfo();
  ASSERT_TRUE(CheckRunInfo(info).ok()) << CheckRunInfo(info).message();

  uavmec_RunInfo no_flight = info;
  no_flight.flight_params = 0;
  EXPECT_EQ(CheckRunInfo(no_flight).cause(), RejectCause::kDims);
  EXPECT_EQ(CheckRunInfo(no_flight).message(), "flight_params: 0 outside [1, 1048576]");
  uavmec_RunInfo huge = info;
  huge.alloc_params = uavmec_kMaxActorParams + 1;
  EXPECT_EQ(CheckRunInfo(huge).message(), "alloc_params: 1048577 outside [1, 1048576]");
  huge.alloc_params = uavmec_kMaxActorParams;
  EXPECT_TRUE(CheckRunInfo(huge).ok());
  uavmec_RunInfo no_groups = info;
  no_groups.groups = 0;
  EXPECT_EQ(CheckRunInfo(no_groups).cause(), RejectCause::kDims);
  EXPECT_EQ(CheckRunInfo(no_groups).message(), "groups: 0 outside [1, 64]");
}

// Sub-area [0, 100] x [200, 300]; replica r's position is (x, y) at positions[2r], [2r + 1].
TEST(ValidateTest, UavStateInsideItsBoxEdgesIncluded) {
  const Box box{0, 100, 200, 300};
  std::vector<double> positions = {0, 200, 100, 300, 50, 250};  // two corners and the middle
  uavmec_UavState s{};
  s.uav = 1;
  s.replicas = 3;
  s.slot = 2;
  // Rebinds after each change, so that the sample never points at storage a resize freed.
  auto set = [&](std::vector<double> p) {
    positions = std::move(p);
    BindSequence(&s.positions, positions, uavmec_kMaxPositionFloats, "positions");
  };
  set(positions);
  SampleCheck c = CheckUavState(s, SmallDims(), box);
  EXPECT_TRUE(c.ok()) << c.message();
  set({100, 200, 0, 300, 0, 200});  // the other two corners
  EXPECT_TRUE(CheckUavState(s, SmallDims(), box).ok());

  const double inf = std::numeric_limits<double>::infinity();
  struct Outside {
    int index;  // into positions
    double value;
    const char* replica;
  };
  // Each side just outside, one float step beyond the edge, on another replica each time.
  for (const Outside& o : {Outside{0, std::nextafter(0.0, -inf), "replica 0"},
                           Outside{2, std::nextafter(100.0, inf), "replica 1"},
                           Outside{5, std::nextafter(200.0, -inf), "replica 2"},
                           Outside{3, std::nextafter(300.0, inf), "replica 1"}}) {
    std::vector<double> p = {0, 200, 100, 300, 50, 250};
    p[o.index] = o.value;
    set(p);
    c = CheckUavState(s, SmallDims(), box);
    EXPECT_EQ(c.cause(), RejectCause::kRange) << o.index;
    EXPECT_EQ(c.message().rfind("positions: ", 0), 0u) << c.message();
    EXPECT_TRUE(Mentions(c, o.replica)) << c.message();
    EXPECT_TRUE(Mentions(c, "outside its sub-area")) << c.message();
  }

  set({0, 200, 100, 300, 50, std::numeric_limits<double>::quiet_NaN()});
  c = CheckUavState(s, SmallDims(), box);
  EXPECT_FALSE(c.ok());
  EXPECT_EQ(c.cause(), RejectCause::kNonFinite) << c.message();
  // The box check comes after the plain one: a wrong slot is still named as such.
  set({0, 200, 100, 300, 50, 250});
  s.slot = 5;
  c = CheckUavState(s, SmallDims(), box);
  EXPECT_EQ(c.cause(), RejectCause::kRange);
  EXPECT_TRUE(Mentions(c, "slot")) << c.message();
}

}  // namespace
}  // namespace uavmec::transport
