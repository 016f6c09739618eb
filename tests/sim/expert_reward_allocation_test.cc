// expert.kind EXPERT_REWARD_ALLOCATION: the capacity left after the served SDs' minima goes where
// w_res x - w_comp c x^2 gains most, by hand where the answer is known and by the optimality
// conditions over whole episodes.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim/heuristic_policies.h"
#include "sim/layout.h"
#include "sim/sub_area.h"
#include "sim/world.h"
#include "sim_test_util.h"

namespace uavmec::sim {
namespace {

// One UAV over n SDs at its position with equal tasks (c = 1) and f_min / f_max = rho.
std::vector<float> Allocate(double rho, int n, double w_comp) {
  SimParams p = testing::OneUav();
  testing::SetHandChannel(&p);
  testing::SetFixedTasks(&p);
  p.uav_cpu_hz = 8e9 / 3 / rho;
  p.weights[kComp] = w_comp;
  p.expert_allocation = ExpertAllocation::kRewardOptimal;
  return testing::FirstExpertAction(p, std::vector<Point>(n, Point{500, 500})).a2;
}

TEST(ExpertRewardAllocation, ByHand) {
  // w_res 20, w_comp 40, c = 1: each SD's best share is 20 / (2 x 40) = 0.25, below its minimum
  // rho / (1 - 1e-3) = 0.3003: both keep the minimum and 1 - 2 x 0.3003 goes idle;
  // a2 = 0.999 frac + 0.0002.
  const auto a = Allocate(0.3, 2, 40);
  const std::vector<float> want = {0.3002f, 0.3002f, 0.0002f, 0.0002f, 0.3992f};
  for (int j = 0; j < 5; ++j) EXPECT_NEAR(a[j], want[j], 1e-6) << j;
  // w_comp 10 (the default): the best share 1 is above what fits, so the capacity is shared:
  // equal c, equal shares 1/3 (as the heuristic does for equal f_min).
  const auto b = Allocate(0.2, 3, 10);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(b[j], 0.999f / 3 + 0.0002f, 1e-6) << j;
  EXPECT_NEAR(b[4], 0.0002f, 1e-6);
  // w_comp 50, two SDs at rho 0.1: best share 0.2 each (above the 0.1001 minimum), 0.6 idle.
  const auto c = Allocate(0.1, 2, 50);
  EXPECT_NEAR(c[0], 0.999f * 0.2f + 0.0002f, 1e-6);
  EXPECT_NEAR(c[1], 0.999f * 0.2f + 0.0002f, 1e-6);
  EXPECT_NEAR(c[4], 0.999f * 0.6f + 0.0002f, 1e-6);
}

// Over whole episodes of the default scenario: every served SD at or above its minimum, the
// shares summing to 1 with idle, and the KKT conditions of the split: SDs above their minimum
// share one marginal gain w_res - 2 w_comp c x (the price), no SD at its minimum has a larger
// one, and capacity goes idle only at a price of 0.
TEST(ExpertRewardAllocation, SatisfiesTheOptimalityConditions) {
  SimParams p;
  p.expert_allocation = ExpertAllocation::kRewardOptimal;
  const Layout layout = Layout::Generate(p);
  const int replicas = 4;
  World world(p, layout, replicas);
  std::vector<ExpertPolicy> experts;
  for (int u = 0; u < p.num_uavs; ++u) experts.emplace_back(p, world.sub(u));
  world.Reset(3, 0);
  const double w_res = p.weights[kRes], w_comp = p.weights[kComp];
  const double dc_max = p.task_bits_max * p.cycles_per_bit_max;
  const double s = ExpertPolicy::kSmoothing, floor = s / p.AllocDim();
  int checked = 0, split = 0;
  PlayEpisodes(
      world,
      [&](int u, int) {
        SubAreaBatch& sub = world.sub(u);
        experts[u].Act(sub, world.obs(u), world.a1(u), world.a2(u));
        for (int r = 0; r < replicas; ++r) {
          const float* a = world.a2(u) + r * p.AllocDim();
          const int connected = sub.NumConnected(r);
          double price = -1;
          bool any_above = false;
          std::vector<double> x(connected), m(connected), gain(connected);
          for (int k = 0; k < connected; ++k) {
            x[k] = (a[k] - floor) / (1 - s);
            m[k] = sub.ConnectedMinFrequency(r, k) / p.uav_cpu_hz / (1 - s);
            const int local = sub.ConnectedLocal(r, k);
            const double c = sub.task_bits(r, local) * sub.task_cycles_per_bit(r, local) / dc_max;
            gain[k] = w_res - 2 * w_comp * c * x[k];
          }
          for (int k = 0; k < connected; ++k) {
            if (x[k] < 1e-6) continue;  // not served
            EXPECT_GE(x[k], m[k] - 1e-5);
            if (x[k] > m[k] + 1e-4) {
              if (price < 0) price = gain[k];
              EXPECT_NEAR(gain[k], price, 1e-3) << "SDs above their minimum share one price";
              any_above = true;
            }
          }
          for (int k = 0; k < connected; ++k) {
            if (x[k] > 1e-6 && x[k] <= m[k] + 1e-4 && any_above) {
              EXPECT_LE(gain[k], price + 1e-3) << "an SD at its minimum would gain more";
            }
          }
          const double idle = (a[p.AllocDim() - 1] - floor) / (1 - s);
          double total = idle;
          for (int k = 0; k < connected; ++k) total += x[k];
          EXPECT_NEAR(total, 1.0, 1e-4) << "the shares fit the capacity exactly";
          if (idle > 1e-4 && any_above) {
            EXPECT_NEAR(price, 0.0, 1e-3);
          }
          split += any_above;
          ++checked;
        }
      },
      [](int, int) {});
  EXPECT_GT(checked, 100);
  EXPECT_GT(split, 10) << "the split was exercised";
}

}  // namespace
}  // namespace uavmec::sim
