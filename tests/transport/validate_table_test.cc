// Table-driven validation: every floating field of every inbound type gets NaN, +Inf and -Inf in
// turn (at one element in the middle), and the check must refuse it as non-finite, naming the
// field. A field whose Finite check is missing, or named after another, fails its row.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "rl/trajectory.h"
#include "test_util.h"
#include "transport/convert.h"
#include "transport/validate.h"

namespace uavmec::transport {
namespace {

using testing::SmallDims;
using testing::TrajectoryData;
using testing::WeightsData;

const double kBad[] = {std::numeric_limits<double>::quiet_NaN(),
                       std::numeric_limits<double>::infinity(),
                       -std::numeric_limits<double>::infinity()};

template <typename T>
void SetMiddle(std::vector<T>* v, double x) {
  ASSERT_FALSE(v->empty());
  (*v)[v->size() / 2] = static_cast<T>(x);
}

void ExpectNonFinite(const SampleCheck& c, const std::string& field, double bad) {
  EXPECT_EQ(c.cause(), RejectCause::kNonFinite) << field << " = " << bad << ": " << c.message();
  EXPECT_EQ(c.message().rfind(field + ": ", 0), 0u)
      << field << " = " << bad << " named as: " << c.message();
}

TEST(ValidateTable, EveryTrajectoryFloatFieldRefusesNaNAndInf) {
  const std::vector<std::pair<std::string, std::function<void(TrajectoryData&, double)>>> fields = {
      {"obs", [](TrajectoryData& d, double x) { SetMiddle(&d.obs, x); }},
      {"a1", [](TrajectoryData& d, double x) { SetMiddle(&d.a1, x); }},
      {"a2", [](TrajectoryData& d, double x) { SetMiddle(&d.a2, x); }},
      {"logp_flight", [](TrajectoryData& d, double x) { SetMiddle(&d.logp_flight, x); }},
      {"logp_alloc", [](TrajectoryData& d, double x) { SetMiddle(&d.logp_alloc, x); }},
      {"reward", [](TrajectoryData& d, double x) { SetMiddle(&d.reward, x); }},
      {"reward_terms", [](TrajectoryData& d, double x) { SetMiddle(&d.reward_terms, x); }},
      {"f_total", [](TrajectoryData& d, double x) { SetMiddle(&d.f_total, x); }},
      {"t_total", [](TrajectoryData& d, double x) { SetMiddle(&d.t_total, x); }},
      {"e_move", [](TrajectoryData& d, double x) { SetMiddle(&d.e_move, x); }},
      {"e_comp", [](TrajectoryData& d, double x) { SetMiddle(&d.e_comp, x); }},
  };
  {
    TrajectoryData clean(SmallDims());
    ASSERT_TRUE(CheckTrajectory(clean.sample, SmallDims()).ok())
        << CheckTrajectory(clean.sample, SmallDims()).message();
  }
  for (const auto& [name, spoil] : fields) {
    for (double bad : kBad) {
      TrajectoryData d(SmallDims());
      spoil(d, bad);
      ExpectNonFinite(CheckTrajectory(d.sample, SmallDims()), name, bad);
    }
  }
}

TEST(ValidateTable, EveryPolicyWeightsFloatFieldRefusesNaNAndInf) {
  const std::vector<std::pair<std::string, std::function<void(WeightsData&, double)>>> fields = {
      {"flight_params", [](WeightsData& w, double x) { SetMiddle(&w.flight_params, x); }},
      {"alloc_params", [](WeightsData& w, double x) { SetMiddle(&w.alloc_params, x); }},
      {"obs_mean", [](WeightsData& w, double x) { SetMiddle(&w.obs_mean, x); }},
      {"obs_var", [](WeightsData& w, double x) { SetMiddle(&w.obs_var, x); }},
  };
  {
    WeightsData clean(SmallDims(), 1, 3);
    ASSERT_TRUE(CheckPolicyWeights(clean.sample, SmallDims()).ok());
  }
  for (const auto& [name, spoil] : fields) {
    for (double bad : kBad) {
      WeightsData w(SmallDims(), 1, 3);
      spoil(w, bad);
      ExpectNonFinite(CheckPolicyWeights(w.sample, SmallDims()), name, bad);
    }
  }
}

// A valid expert set of `count` pairs for SmallDims(): obs ramp, flight in [-1, 1], allocations
// on the simplex.
rl::ExpertSamples ValidExpert(int count) {
  const RunDims d = SmallDims();
  rl::ExpertSamples e;
  e.uav = 1;
  e.count = count;
  e.obs_dim = static_cast<int>(d.obs_dim);
  e.flight_dim = static_cast<int>(d.flight_dim);
  e.alloc_dim = static_cast<int>(d.alloc_dim);
  e.obs = testing::Ramp(static_cast<size_t>(count) * d.obs_dim, -2);
  e.flight.assign(static_cast<size_t>(count) * d.flight_dim, 0.25f);
  e.alloc.assign(static_cast<size_t>(count) * d.alloc_dim, 1.0f / static_cast<float>(d.alloc_dim));
  return e;
}

TEST(ValidateTable, EveryExpertSamplesFloatFieldRefusesNaNAndInf) {
  const std::vector<std::pair<std::string, std::function<void(rl::ExpertSamples&, double)>>>
      fields = {
          {"obs", [](rl::ExpertSamples& e, double x) { SetMiddle(&e.obs, x); }},
          {"a1", [](rl::ExpertSamples& e, double x) { SetMiddle(&e.flight, x); }},
          {"a2", [](rl::ExpertSamples& e, double x) { SetMiddle(&e.alloc, x); }},
      };
  {
    const rl::ExpertSamples clean = ValidExpert(6);
    uavmec_ExpertSamples s;
    BindExpertSamples(clean, 0, &s);
    ASSERT_TRUE(CheckExpertSamples(s, SmallDims()).ok())
        << CheckExpertSamples(s, SmallDims()).message();
  }
  for (const auto& [name, spoil] : fields) {
    for (double bad : kBad) {
      rl::ExpertSamples e = ValidExpert(6);
      spoil(e, bad);
      uavmec_ExpertSamples s;
      BindExpertSamples(e, 0, &s);
      ExpectNonFinite(CheckExpertSamples(s, SmallDims()), name, bad);
    }
  }
}

TEST(ValidateTable, UavStatePositionsRefuseNaNAndInfWithOrWithoutABox) {
  const RunDims d = SmallDims();
  const Box area{0, 1000, 0, 1000};
  for (double bad : kBad) {
    std::vector<double> positions(2 * d.replicas, 10.0);
    SetMiddle(&positions, bad);
    uavmec_UavState s;
    BindUavState(0, 1, 96, 2, positions, &s);
    ExpectNonFinite(CheckUavState(s, d), "positions", bad);
    ExpectNonFinite(CheckUavState(s, d, area), "positions", bad);
  }
}

}  // namespace
}  // namespace uavmec::transport
