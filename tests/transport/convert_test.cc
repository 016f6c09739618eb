// Round trips rl data -> topic type -> rl data through convert.h, checked by the validators, and
// once over DDS on the loopback profile.
#include "transport/convert.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/rng.h"
#include "rl/actor.h"
#include "test_util.h"
#include "transport/endpoint.h"
#include "transport/validate.h"

namespace uavmec::transport {
namespace {

using testing::Ramp;
using testing::SmallDims;

// A complete rl::Trajectory of SmallDims(): uav 1, group 7, distinct values everywhere.
rl::Trajectory MakeTrajectory(const RunDims& d) {
  rl::Trajectory t;
  t.group = 7;
  t.uav = 1;
  t.replicas = static_cast<int>(d.replicas);
  t.slots = static_cast<int>(d.slots);
  t.obs_dim = static_cast<int>(d.obs_dim);
  t.flight_dim = static_cast<int>(d.flight_dim);
  t.alloc_dim = static_cast<int>(d.alloc_dim);
  t.first_episode = 96;
  t.policy_version = 4;
  t.fragment_seq = 2;
  t.fallback_slots = 3;
  t.Resize();
  const size_t n = t.agent_steps();
  t.obs = Ramp(n * t.obs_dim, 1);
  t.flight = Ramp(n * t.flight_dim, -1);
  t.alloc.assign(n * t.alloc_dim, 1.0f / t.alloc_dim);  // simplex points, as CheckTrajectory wants
  t.logp_flight = Ramp(n, -3);
  t.logp_alloc = Ramp(n, -2);
  t.reward = Ramp(n, 10);
  t.terms = Ramp(n * rl::kNumRawRewardTerms, 0);
  for (int r = 0; r < t.replicas; ++r) t.done[(t.slots - 1) * t.replicas + r] = 1;
  for (int r = 0; r < t.replicas; ++r) {
    float* f = &t.episode[r * rl::kNumEpisodeFields];
    f[rl::kOffloads] = 11.0f + r;
    f[rl::kViolations] = static_cast<float>(r);
    f[rl::kFairnessTotal] = 5.5f + r;
    f[rl::kDelayTotal] = 6.25f + r;
    f[rl::kEnergyMove] = 7000.5f + r;
    f[rl::kEnergyComp] = 80.75f + r;
    double sum = 0;
    for (int s = 0; s < t.slots; ++s) sum += t.reward[s * t.replicas + r];
    f[rl::kExtrinsicReturn] = static_cast<float>(sum);
  }
  return t;
}

void ExpectSameTrajectory(const rl::Trajectory& got, const rl::Trajectory& want) {
  EXPECT_EQ(got.group, want.group);
  EXPECT_EQ(got.uav, want.uav);
  EXPECT_EQ(got.replicas, want.replicas);
  EXPECT_EQ(got.slots, want.slots);
  EXPECT_EQ(got.obs_dim, want.obs_dim);
  EXPECT_EQ(got.flight_dim, want.flight_dim);
  EXPECT_EQ(got.alloc_dim, want.alloc_dim);
  EXPECT_EQ(got.first_episode, want.first_episode);
  EXPECT_EQ(got.policy_version, want.policy_version);
  EXPECT_EQ(got.fragment_seq, want.fragment_seq);
  EXPECT_EQ(got.fallback_slots, want.fallback_slots);
  EXPECT_EQ(got.obs, want.obs);
  EXPECT_EQ(got.flight, want.flight);
  EXPECT_EQ(got.alloc, want.alloc);
  EXPECT_EQ(got.logp_flight, want.logp_flight);
  EXPECT_EQ(got.logp_alloc, want.logp_alloc);
  EXPECT_EQ(got.reward, want.reward);
  EXPECT_EQ(got.terms, want.terms);
  EXPECT_EQ(got.done, want.done);
  EXPECT_EQ(got.episode, want.episode);
}

TEST(ConvertTest, TrajectoryRoundTripsAndValidates) {
  const RunDims dims = SmallDims();
  const rl::Trajectory t = MakeTrajectory(dims);
  TrajectoryScratch keep;
  uavmec_Trajectory s;
  BindTrajectory(t, "run_a", &keep, &s);
  EXPECT_STREQ(s.run_id, "run_a");
  EXPECT_EQ(s.steps, dims.steps());
  EXPECT_EQ(s.episode, 96u);
  // The learner's fallback count and the reproducibility verdict come from this field only.
  EXPECT_EQ(s.fallback_slots, 3u);
  // Zero-copy: the big arrays are the rl struct's own storage.
  EXPECT_EQ(s.obs._buffer, t.obs.data());
  EXPECT_FALSE(s.obs._release);
  EXPECT_EQ(View(s.offloads)[2], 13u);
  const SampleCheck check = CheckTrajectory(s, dims);
  ASSERT_TRUE(check.ok()) << check.message();
  ExpectSameTrajectory(ToTrajectory(s, static_cast<int>(dims.slots)), t);
}

TEST(ConvertTest, TrajectoryBindRefusesWhatDoesNotFit) {
  const RunDims dims = SmallDims();
  rl::Trajectory t = MakeTrajectory(dims);
  TrajectoryScratch keep;
  uavmec_Trajectory s;
  EXPECT_THROW(BindTrajectory(t, std::string(uavmec_kMaxNameLength + 1, 'x'), &keep, &s),
               std::invalid_argument);
  t.first_episode = -1;
  EXPECT_THROW(BindTrajectory(t, "r", &keep, &s), std::invalid_argument);
  t.first_episode = 0;
  t.obs.pop_back();
  EXPECT_THROW(BindTrajectory(t, "r", &keep, &s), std::invalid_argument);
}

TEST(ConvertTest, ToTrajectoryRefusesStepsThatAreNotReplicasTimesSlots) {
  const RunDims dims = SmallDims();
  const rl::Trajectory t = MakeTrajectory(dims);
  TrajectoryScratch keep;
  uavmec_Trajectory s;
  BindTrajectory(t, "r", &keep, &s);
  EXPECT_THROW(ToTrajectory(s, static_cast<int>(dims.slots) + 1), std::invalid_argument);
}

// The weights of a real actor survive the trip, pass CheckPolicyWeights (flight_params carries
// the log-std after the Mlp parameters) and make a second actor act identically.
TEST(ConvertTest, ActorWeightsRoundTripIntoAnotherActor) {
  const int obs_dim = 7, alloc_dim = 4, hidden = 8, layers = 2;
  rl::Actor a(obs_dim, alloc_dim, hidden, layers);
  Rng init(3);
  a.Init(init, -0.5);
  const rl::ActorWeights w = a.ExportWeights(1, 42);
  WeightsScratch keep;
  uavmec_PolicyWeights s;
  BindWeights(w, &keep, &s);
  EXPECT_EQ(s.version, 42u);
  EXPECT_EQ(s.flight_params._length, w.flight.size());
  RunDims dims;
  dims.num_uavs = 2;
  dims.obs_dim = obs_dim;
  dims.flight_dim = rl::kFlightDim;
  dims.alloc_dim = alloc_dim;
  dims.slots = 4;
  dims.replicas = 3;
  dims.flight_params = static_cast<uint32_t>(w.flight.size());
  dims.alloc_params = static_cast<uint32_t>(w.alloc.size());
  const SampleCheck check = CheckPolicyWeights(s, dims);
  ASSERT_TRUE(check.ok()) << check.message();

  const rl::ActorWeights back = ToWeights(s);
  EXPECT_EQ(back.uav, 1);
  EXPECT_EQ(back.version, 42);
  EXPECT_EQ(back.flight_sizes, w.flight_sizes);
  EXPECT_EQ(back.alloc_sizes, w.alloc_sizes);
  EXPECT_EQ(back.flight, w.flight);
  EXPECT_EQ(back.alloc, w.alloc);
  EXPECT_EQ(back.obs_mean, w.obs_mean);
  EXPECT_EQ(back.obs_var, w.obs_var);

  rl::Actor b(obs_dim, alloc_dim, hidden, layers);
  b.ImportWeights(back);
  const int batch = 3;
  const std::vector<float> obs = Ramp(obs_dim * batch, -1);
  std::vector<float> a1a(2 * batch), a2a(alloc_dim * batch), a1b(a1a), a2b(a2a);
  std::vector<float> lfa(batch), laa(batch), lfb(batch), lab(batch);
  Rng ra(9), rb(9);
  a.Act(obs.data(), batch, &ra, a1a.data(), a2a.data(), lfa.data(), laa.data());
  b.Act(obs.data(), batch, &rb, a1b.data(), a2b.data(), lfb.data(), lab.data());
  EXPECT_EQ(a1a, a1b);
  EXPECT_EQ(a2a, a2b);
  EXPECT_EQ(lfa, lfb);
  EXPECT_EQ(laa, lab);
}

TEST(ConvertTest, ExpertSamplesRoundTripAndBound) {
  const RunDims dims = SmallDims();
  rl::ExpertSamples e;
  e.uav = 1;
  e.count = 6;
  e.obs_dim = static_cast<int>(dims.obs_dim);
  e.alloc_dim = static_cast<int>(dims.alloc_dim);
  e.obs = Ramp(6 * e.obs_dim, 2);
  e.flight.assign(6 * e.flight_dim, 0.25f);  // the expert acts inside [-1, 1]
  e.alloc.assign(6 * e.alloc_dim, 1.0f / e.alloc_dim);
  uavmec_ExpertSamples s;
  BindExpertSamples(e, 5, &s);
  EXPECT_EQ(s.seq, 5u);
  const SampleCheck check = CheckExpertSamples(s, dims);
  ASSERT_TRUE(check.ok()) << check.message();
  const rl::ExpertSamples back = ToExpertSamples(s);
  EXPECT_EQ(back.uav, 1);
  EXPECT_EQ(back.count, 6);
  EXPECT_EQ(back.obs_dim, e.obs_dim);
  EXPECT_EQ(back.flight_dim, e.flight_dim);
  EXPECT_EQ(back.alloc_dim, e.alloc_dim);
  EXPECT_EQ(back.obs, e.obs);
  EXPECT_EQ(back.flight, e.flight);
  EXPECT_EQ(back.alloc, e.alloc);

  e.count = uavmec_kMaxSteps + 1;
  EXPECT_THROW(BindExpertSamples(e, 6, &s), std::invalid_argument);
}

TEST(ConvertTest, UavStateBindsPositions) {
  const RunDims dims = SmallDims();
  std::vector<double> positions;
  for (float v : Ramp(2 * dims.replicas, 100)) positions.push_back(v);
  uavmec_UavState s;
  BindUavState(7, 1, 96, 4, positions, &s);
  EXPECT_EQ(s.group, 7u);
  EXPECT_EQ(s.uav, 1u);
  EXPECT_EQ(s.episode, 96u);
  EXPECT_EQ(s.slot, 4u);
  EXPECT_EQ(s.replicas, dims.replicas);
  EXPECT_TRUE(CheckUavState(s, dims).ok());
  EXPECT_THROW(BindUavState(0, 0, 0, 0, std::vector<double>(3), &s), std::invalid_argument);
}

// The same trajectory through a real writer and reader: what the worker sends is what the
// learner rebuilds.
TEST(ConvertTest, TrajectoryOverDds) {
  setenv("CYCLONEDDS_URI",
         (std::string("file://") + UAVMEC_SOURCE_DIR + "/deploy/dds/loopback.xml").c_str(), 1);
  const dds_domainid_t domain = 10 + static_cast<dds_domainid_t>(getpid() % 200);
  const std::string run = "c" + std::to_string(getpid()) + "_convert";
  const RunDims dims = SmallDims();
  const rl::Trajectory t = MakeTrajectory(dims);
  RunSession a(run, domain);
  RunSession b(run, domain);
  Writer<uavmec_Trajectory> writer(a.publisher());
  Reader<uavmec_Trajectory> reader(b.subscriber());
  ASSERT_TRUE(writer.WaitForMatch(DDS_SECS(3)));
  ASSERT_TRUE(reader.WaitForMatch(DDS_SECS(3)));
  {
    TrajectoryScratch keep;
    uavmec_Trajectory s;
    BindTrajectory(t, run, &keep, &s);
    writer.Write(s);
  }
  ASSERT_TRUE(reader.WaitForData(DDS_SECS(3)));
  size_t n = reader.Take([&](const uavmec_Trajectory& got, const dds_sample_info_t&) {
    ASSERT_TRUE(CheckTrajectory(got, dims).ok());
    EXPECT_EQ(std::string(got.run_id), run);
    ExpectSameTrajectory(ToTrajectory(got, static_cast<int>(dims.slots)), t);
  });
  EXPECT_EQ(n, 1u);
}

}  // namespace
}  // namespace uavmec::transport

namespace uavmec::transport {
namespace {

// Every cause the learner counts lands in one field, the sums of the folded ones add up, and a
// cause with no field is returned rather than folded into another.
TEST(FillDropCounters, EveryCauseHasOneFieldAndUnknownOnesAreReturned) {
  const std::map<std::string, std::int64_t> drops = {{"stale", 1},
                                                     {"future", 2},
                                                     {"dims", 3},
                                                     {"range", 4},
                                                     {"uav", 5},
                                                     {"group", 6},
                                                     {"non_finite", 7},
                                                     {"run", 8},
                                                     {"incomplete_world", 9},
                                                     {"duplicate", 10},
                                                     {"impostor", 11},
                                                     {"expert_impostor", 12},
                                                     {"expert_dims", 13},
                                                     {"expert_range", 14},
                                                     {"expert_non_finite", 15},
                                                     {"expert_uav", 16},
                                                     {"expert_overflow", 17},
                                                     {"from_the_future", 18}};
  uavmec_LearnerStatus s{};
  s.dropped_stale = 99;  // stale values are overwritten, not added to
  const std::vector<std::string> unknown = FillDropCounters(drops, &s);
  EXPECT_EQ(unknown, std::vector<std::string>{"from_the_future"});
  EXPECT_EQ(s.dropped_stale, 1u);
  EXPECT_EQ(s.dropped_future, 2u);
  EXPECT_EQ(s.dropped_dims, 3u);
  EXPECT_EQ(s.dropped_range, 4u + 5 + 6);
  EXPECT_EQ(s.dropped_non_finite, 7u);
  EXPECT_EQ(s.dropped_run, 8u);
  EXPECT_EQ(s.dropped_incomplete_world, 9u);
  EXPECT_EQ(s.dropped_duplicate, 10u);
  EXPECT_EQ(s.dropped_impostor, 11u + 12);
  EXPECT_EQ(s.dropped_expert, 13u + 14 + 15 + 16);
  EXPECT_EQ(s.dropped_expert_overflow, 17u);
  EXPECT_EQ(s.fragment_gaps, 0u);  // not a drop cause: the learner counts gaps itself
}

TEST(FillDropCounters, SaturatesInsteadOfWrapping) {
  uavmec_LearnerStatus s{};
  FillDropCounters({{"uav", 4000000000}, {"group", 4000000000}}, &s);
  EXPECT_EQ(s.dropped_range, UINT32_MAX);
}

}  // namespace
}  // namespace uavmec::transport
