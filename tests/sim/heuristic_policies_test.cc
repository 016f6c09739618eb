// The heuristic Expert of docs/model.md section 10: its flight target, its allocation by hand on
// scenarios with known f_min, and the feasibility of that allocation after the smoothing
// (1 - 1e-3) a2 + 1e-3 / (S + 1) on whole episodes of the default scenario.
#include "sim/heuristic_policies.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "sim/layout.h"
#include "sim/sub_area.h"
#include "sim/world.h"
#include "sim_test_util.h"

namespace uavmec::sim {
namespace {

using testing::MakeLayout;
using testing::OneUav;

constexpr std::int64_t kEpisode0 = 0;
constexpr double kFloor = 1e-3 / 5;  // the smoothing's share of each of the S + 1 = 5 components

// One UAV at (500, 500) under the hand channel with fixed tasks: every SD placed at (500, 500)
// has f_min = 8e9 / 3 Hz, and f_max = f_min / rho, so rho = f_min / f_max is chosen per case.
struct ExpertCase {
  double rho;
  int num_sds;
  std::vector<float> a2;  // expected, S + 1 = 5 components
  int served;
};

class ExpertAllocation : public ::testing::TestWithParam<ExpertCase> {};

TEST_P(ExpertAllocation, MatchesHandComputationAndStaysFeasible) {
  const ExpertCase& e = GetParam();
  SimParams p = OneUav();
  testing::SetHandChannel(&p);
  testing::SetFixedTasks(&p);
  p.uav_cpu_hz = 8e9 / 3 / e.rho;
  const Layout layout = MakeLayout(p, std::vector<Point>(e.num_sds, Point{500, 500}));
  SubAreaBatch sub(p, layout, 0, 1);
  sub.Reset(1, &kEpisode0);
  ExpertPolicy expert(p, sub);
  std::vector<float> obs(p.ObsDim()), a1(2), a2(p.AllocDim());
  sub.Observe(nullptr, obs.data());
  expert.Act(sub, obs.data(), a1.data(), a2.data());
  // The target is the UAV's own position (every candidate ties; the lowest index wins): hover.
  EXPECT_FLOAT_EQ(a1[1], -1.0f);
  for (int j = 0; j < p.AllocDim(); ++j) EXPECT_NEAR(a2[j], e.a2[j], 1e-6) << "component " << j;
  sub.Step(a1.data(), a2.data());
  EXPECT_EQ(sub.stats(0).offloads, e.served);
  EXPECT_EQ(sub.stats(0).violations, std::min(e.num_sds, p.max_served) - e.served);
}

// need = rho / (1 - 1e-3) per SD, taken while it fits in what is left of 1; the remainder goes to
// the SDs taken in proportion to f_min (equal here); then a2 = 0.999 frac + 0.0002.
INSTANTIATE_TEST_SUITE_P(
    HandCases, ExpertAllocation,
    ::testing::Values(
        // need 0.5003: the second no longer fits (0.4997 left), so the first gets everything,
        // 0.9992 >= 0.4998. Without the 1 / (1 - 1e-3) both would get 0.4997 < 0.4998.
        ExpertCase{0.4998, 2, {0.9992f, 0.0002f, 0.0002f, 0.0002f, 0.0002f}, 1},
        // need 0.26693: three fit, the fourth does not; the remainder makes each 1/3:
        // 0.999 / 3 + 0.0002 = 0.3332.
        ExpertCase{0.8 / 3, 4, {0.3332f, 0.3332f, 0.3332f, 0.0002f, 0.0002f}, 3},
        // need 0.3003 each: all three fit.
        ExpertCase{0.3, 3, {0.3332f, 0.3332f, 0.3332f, 0.0002f, 0.0002f}, 3},
        // need 0.99990 fits: 0.9992 >= 0.9989.
        ExpertCase{0.9989, 1, {0.9992f, 0.0002f, 0.0002f, 0.0002f, 0.0002f}, 1},
        // need 1.0005 does not fit (0.9992 < 0.9995 would miss the deadline): all idle.
        ExpertCase{0.9995, 1, {0.0002f, 0.0002f, 0.0002f, 0.0002f, 0.9992f}, 0},
        // Five SDs below, S = 4 connected, need 0.2002 each: four fit, 0.1992 shared, 1/4 each.
        ExpertCase{0.2, 5, {0.24995f, 0.24995f, 0.24995f, 0.24995f, 0.0002f}, 4}));

// A sub-area without any SD (possible for a small M or a fine grid): the Expert hovers and leaves
// the whole capacity idle, and the slot serves nothing.
TEST(ExpertPolicy, EmptySubAreaHoversAndLeavesEverythingIdle) {
  const SimParams p = OneUav();
  const Layout layout = MakeLayout(p, {});
  SubAreaBatch sub(p, layout, 0, 1);
  sub.Reset(1, &kEpisode0);
  ExpertPolicy expert(p, sub);
  std::vector<float> obs(p.ObsDim()), a1(2), a2(p.AllocDim());
  sub.Observe(nullptr, obs.data());
  expert.Act(sub, obs.data(), a1.data(), a2.data());
  EXPECT_FLOAT_EQ(a1[0], -1.0f);
  EXPECT_FLOAT_EQ(a1[1], -1.0f);
  const float want[5] = {0.0002f, 0.0002f, 0.0002f, 0.0002f, 0.9992f};
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(a2[j], want[j], 1e-6) << j;
  for (int j = 3; j < p.ObsDim(); ++j) EXPECT_EQ(obs[j], 0.0f) << j;  // nothing to observe
  sub.Step(a1.data(), a2.data());
  EXPECT_EQ(sub.record(0).num_connected, 0);
  EXPECT_EQ(sub.stats(0).offloads + sub.stats(0).violations, 0);
}

// Whole episodes, every slot of every sub-area: the smoothed allocation is a point of the simplex
// inside the Dirichlet's support, every SD the Expert gives more than the smoothing floor is
// served (f >= f_min), and the served SDs are the cheapest: none left out has a lower f_min than
// one served, and the cheapest left out would not have fitted. Two scenarios: f_max = 8 GHz
// (capacity often short), and R = 200 m with P_t = 1 mW (some covered tasks infeasible).
class ExpertFeasibility : public ::testing::TestWithParam<int> {};

TEST_P(ExpertFeasibility, SmoothedAllocationStaysFeasibleOverWholeEpisodes) {
  SimParams p;
  if (GetParam() == 0) {
    p.uav_cpu_hz = 8e9;
  } else {
    p.coverage_radius_m = 200;
    p.sd_tx_power_w = 1e-3;
  }
  const Layout layout = Layout::Generate(p);
  const int replicas = 8;
  World world(p, layout, replicas);
  std::vector<ExpertPolicy> experts;
  for (int u = 0; u < p.num_uavs; ++u) experts.emplace_back(p, world.sub(u));
  world.Reset(5, 0);
  const double f_max = p.uav_cpu_hz;
  int allocated = 0, left_out = 0, infeasible = 0;
  while (!world.Done()) {
    world.Observe();
    for (int u = 0; u < p.num_uavs; ++u) {
      experts[u].Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u));
    }
    world.Step();
    for (int u = 0; u < p.num_uavs; ++u) {
      for (int r = 0; r < replicas; ++r) {
        const float* a = world.a2(u) + r * p.AllocDim();
        const SlotRecord& rec = world.sub(u).record(r);
        double sum = 0;
        for (int j = 0; j < p.AllocDim(); ++j) {
          EXPECT_GE(a[j], kFloor * (1 - 1e-6));
          sum += a[j];
        }
        EXPECT_NEAR(sum, 1.0, 1e-6);
        double max_served = 0, min_left = INFINITY, need_served = 0;
        bool any_left = false;
        for (int k = 0; k < rec.num_connected; ++k) {
          const ConnectedSd& c = rec.connected[k];
          const bool given = a[k] > 2 * kFloor;
          EXPECT_EQ(c.served, given) << "uav " << u << " replica " << r << " slot " << k;
          if (given) {
            ++allocated;
            EXPECT_GE(c.f_hz, c.f_min_hz);
            max_served = std::max(max_served, c.f_min_hz);
            need_served += c.f_min_hz / f_max / (1 - 1e-3);
          } else {
            any_left = true;
            if (std::isinf(c.f_min_hz)) ++infeasible;
            min_left = std::min(min_left, c.f_min_hz);
          }
        }
        if (any_left) {
          ++left_out;
          EXPECT_LE(max_served, min_left);
          EXPECT_GT(need_served + min_left / f_max / (1 - 1e-3), 1.0);
        }
      }
    }
  }
  // The episodes exercised the allocation, a shortage of capacity and (second scenario)
  // infeasible tasks.
  EXPECT_GT(allocated, 1000);
  EXPECT_GT(left_out, 20);
  if (GetParam() == 1) {
    EXPECT_GT(infeasible, 5);
  }
}

INSTANTIATE_TEST_SUITE_P(TwoScenarios, ExpertFeasibility, ::testing::Values(0, 1));

// Flight: the target is the SD position covering the most fairness-weighted feasible SDs (ties to
// the lowest index); the UAV flies straight to it, at most d_max = 150 m.
TEST(ExpertPolicy, FliesTowardsTheBestCoveredCluster) {
  struct Case {
    std::vector<Point> sds;
    float a1_0, a1_1;  // theta = pi (a1_0 + 1), d = 150 (a1_1 + 1) / 2
    Point landing;
  };
  const Case cases[] = {
      // One SD west, a cluster of three 300 m east: target SD 1 at (800, 500), 150 m east.
      {{{200, 500}, {800, 500}, {800, 510}, {805, 500}}, -1.0f, 1.0f, {650, 500}},
      // The cluster west: theta = pi.
      {{{800, 500}, {200, 500}, {200, 510}, {195, 500}}, 0.0f, 1.0f, {350, 500}},
      // A cluster 60 m north: theta = pi / 2, d = 60, the UAV lands on SD 1.
      {{{900, 900}, {500, 560}, {510, 560}}, -0.5f, -0.2f, {500, 560}},
      // 60 m south: atan2 gives -pi / 2, encoded as 3 pi / 2.
      {{{900, 900}, {500, 440}, {490, 440}}, 0.5f, -0.2f, {500, 440}},
  };
  for (const Case& c : cases) {
    const SimParams p = OneUav();
    const Layout layout = MakeLayout(p, c.sds);
    SubAreaBatch sub(p, layout, 0, 1);
    sub.Reset(1, &kEpisode0);
    ExpertPolicy expert(p, sub);
    std::vector<float> obs(p.ObsDim()), a1(2), a2(p.AllocDim());
    sub.Observe(nullptr, obs.data());
    expert.Act(sub, obs.data(), a1.data(), a2.data());
    EXPECT_NEAR(a1[0], c.a1_0, 1e-6);
    EXPECT_NEAR(a1[1], c.a1_1, 1e-6);
    sub.Step(a1.data(), a2.data());
    EXPECT_NEAR(sub.position(0)[0], c.landing[0], 1e-3);
    EXPECT_NEAR(sub.position(0)[1], c.landing[1], 1e-3);
  }
}

// The target score weighs each SD by its fairness 1 - lambda b / T. Two SDs below the UAV are both
// served in slot 0 (small tasks); in slot 1 (T = 2) they score 2 (1 - lambda / 2) against 1 for a
// lone SD 200 m east: lambda = 1.5 scores 0.5 and the UAV leaves (150 m east), lambda = 1 ties
// and the lowest index keeps it where it is, lambda = 0.5 scores 1.5 and it stays.
TEST(ExpertPolicy, TargetScoreUsesFairnessWithLambda) {
  for (const double lambda : {1.5, 1.0, 0.5}) {
    SCOPED_TRACE(lambda);
    SimParams p = OneUav();
    p.slots = 2;
    p.fairness_lambda = lambda;
    p.task_bits_max = 1e6;
    p.cycles_per_bit_max = 500;
    const Layout layout = MakeLayout(p, {{500, 500}, {505, 500}, {700, 500}});
    SubAreaBatch sub(p, layout, 0, 1);
    sub.Reset(1, &kEpisode0);
    ExpertPolicy expert(p, sub);
    std::vector<float> obs(p.ObsDim()), a1(2), a2(p.AllocDim()), reward(1), terms(kNumRewardTerms);
    sub.Observe(nullptr, obs.data());
    expert.Act(sub, obs.data(), a1.data(), a2.data());
    EXPECT_FLOAT_EQ(a1[1], -1.0f);  // already on SD 0: d = 0
    sub.Step(a1.data(), a2.data());
    sub.FinishSlot(nullptr, reward.data(), terms.data());
    ASSERT_EQ(sub.stats(0).offloads, 2);
    sub.Observe(nullptr, obs.data());
    expert.Act(sub, obs.data(), a1.data(), a2.data());
    EXPECT_FLOAT_EQ(a1[0], -1.0f);                      // east, or theta = 0 when hovering
    EXPECT_FLOAT_EQ(a1[1], lambda > 1 ? 1.0f : -1.0f);  // d_max, or stay
  }
}

// No covered task is feasible from any SD position (tau = 0.4 s, under the upload's 0.5 s even
// straight below an SD): every target scores 0, and the tie goes to the lowest index like any
// other tie, so the UAV heads for SD 0, 150 m north (theta = pi / 2, d = d_max); only an empty
// cell hovers. Nothing is allocated: all idle.
TEST(ExpertPolicy, WithNothingFeasibleItStillHeadsForSdZero) {
  SimParams p = OneUav();
  testing::SetHandChannel(&p);
  testing::SetFixedTasks(&p);
  p.deadline_s_min = p.deadline_s_max = 0.4;
  const testing::ExpertAction act = testing::FirstExpertAction(p, {{500, 700}, {500, 400}});
  EXPECT_FLOAT_EQ(act.a1[0], -0.5f);
  EXPECT_FLOAT_EQ(act.a1[1], 1.0f);
  EXPECT_FLOAT_EQ(act.a2[p.AllocDim() - 1], static_cast<float>(1.0 - 1e-3 + 1e-3 / 5));
}

// Random (docs/model.md section 9): a1 uniform in [-1, 1]^2 (mean 0, variance 1/3) and a2 from
// Dirichlet(1, ..., 1) over S + 1 = 5 components (each Beta(1, 4): mean 1/5, variance 4 / 150).
// 4000 replicas at once; the bounds are over 4 standard errors wide.
TEST(RandomPolicy, FlightIsUniformAndAllocationIsDirichletOne) {
  const SimParams p;
  const Layout layout = MakeLayout(p, {{100, 100}});
  const int n = 4000;
  SubAreaBatch sub(p, layout, 0, n);
  std::vector<std::int64_t> ids(n);
  for (int r = 0; r < n; ++r) ids[r] = r;
  sub.Reset(3, ids.data());
  RandomPolicy random(p, 0, n);
  random.BeginEpisodes(3, ids.data());
  std::vector<float> a1(2 * n), a2(p.AllocDim() * n);
  random.Act(sub, nullptr, a1.data(), a2.data());
  double s1[2] = {0, 0}, s2[2] = {0, 0}, m1[5] = {}, m2[5] = {};
  int outside = 0, off_simplex = 0;
  for (int r = 0; r < n; ++r) {
    for (int j = 0; j < 2; ++j) {
      const double x = a1[2 * r + j];
      outside += x < -1.0 || x > 1.0;
      s1[j] += x;
      s2[j] += x * x;
    }
    double sum = 0;
    for (int j = 0; j < 5; ++j) {
      const double x = a2[5 * r + j];
      off_simplex += x < 0.0;
      sum += x;
      m1[j] += x;
      m2[j] += x * x;
    }
    off_simplex += std::abs(sum - 1.0) > 1e-6;
  }
  EXPECT_EQ(outside, 0);
  EXPECT_EQ(off_simplex, 0);
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(s1[j] / n, 0.0, 0.04);
    EXPECT_NEAR(s2[j] / n - (s1[j] / n) * (s1[j] / n), 1.0 / 3.0, 0.02);
  }
  for (int j = 0; j < 5; ++j) {
    EXPECT_NEAR(m1[j] / n, 0.2, 0.011);
    EXPECT_NEAR(m2[j] / n - (m1[j] / n) * (m1[j] / n), 4.0 / 150.0, 0.006);
  }
}

// An SD whose need is exactly what is left of the capacity is taken: two SDs below the UAV with
// need = f_min / f_max / (1 - 1e-3) = 0.5 exactly (f_max found by stepping f_min / 0.4995 a few
// ulps until that quotient is 0.5 in double). The first leaves 0.5, the second fits it: both get
// 0.999 x 0.5 + 0.0002 = 0.4997 and both are served; leaving the second out would give the first
// 0.9992 and serve one.
TEST(ExpertPolicy, AnSdWhoseNeedEqualsWhatIsLeftIsTaken) {
  SimParams p = OneUav();
  testing::SetHandChannel(&p);
  testing::SetFixedTasks(&p);
  const std::vector<Point> sds(2, Point{500, 500});
  double f_min = 0;
  {
    const Layout probe_layout = MakeLayout(p, sds);
    SubAreaBatch probe(p, probe_layout, 0, 1);
    probe.Reset(1, &kEpisode0);
    ASSERT_EQ(probe.NumConnected(0), 2);
    f_min = probe.ConnectedMinFrequency(0, 0);
    ASSERT_EQ(probe.ConnectedMinFrequency(0, 1), f_min);
  }
  const double smoothing = 1 - 1e-3;
  double f_max = f_min / (0.5 * smoothing);
  for (int i = 0; i < 64 && f_min / f_max / smoothing != 0.5; ++i) {
    f_max = std::nextafter(f_max, f_min / f_max / smoothing > 0.5 ? INFINITY : 0.0);
  }
  ASSERT_EQ(f_min / f_max / smoothing, 0.5);
  p.uav_cpu_hz = f_max;
  const Layout layout = MakeLayout(p, sds);
  SubAreaBatch sub(p, layout, 0, 1);
  sub.Reset(1, &kEpisode0);
  ExpertPolicy expert(p, sub);
  std::vector<float> obs(p.ObsDim()), a1(2), a2(p.AllocDim());
  sub.Observe(nullptr, obs.data());
  expert.Act(sub, obs.data(), a1.data(), a2.data());
  const float want[5] = {0.4997f, 0.4997f, 0.0002f, 0.0002f, 0.0002f};
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(a2[j], want[j], 1e-6) << "component " << j;
  sub.Step(a1.data(), a2.data());
  EXPECT_EQ(sub.stats(0).offloads, 2);
  EXPECT_EQ(sub.stats(0).violations, 0);
}

}  // namespace
}  // namespace uavmec::sim
