// Reference values of MODEL.md section 2 (Zeng, Xu, Zhang 2019; Al-Hourani et al. 2014).
#include "sim/physics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace uavmec::sim {
namespace {

TEST(PropulsionPower, MatchesZengReferenceValues) {
  const SimParams p;
  EXPECT_NEAR(PropulsionPower(p, 0.0), 168.48, 0.005);
  EXPECT_NEAR(PropulsionPower(p, 30.0), 356.28, 0.005);
}

TEST(PropulsionPower, MinimumPowerAndMinimumEnergyPerMetre) {
  const SimParams p;
  double v_min_power = 0, min_power = 1e9, v_min_energy = 0, min_energy = 1e9;
  for (double v = 0.001; v < 40; v += 0.001) {
    const double power = PropulsionPower(p, v);
    if (power < min_power) min_power = power, v_min_power = v;
    if (power / v < min_energy) min_energy = power / v, v_min_energy = v;
  }
  EXPECT_NEAR(min_power, 126.00, 0.005);
  EXPECT_NEAR(v_min_power, 10.21, 0.005);
  EXPECT_NEAR(v_min_energy, 18.30, 0.0051);  // 18.30 is rounded to 2 decimals
}

TEST(Channel, LosProbabilityAndSpectralEfficiencyReferenceValues) {
  const SimParams p;
  EXPECT_NEAR(SpectralEfficiency(p, 0.0), 12.938, 0.0005);
  EXPECT_NEAR(LosProbability(p, 120.0), 0.9677, 0.00005);
  EXPECT_NEAR(SpectralEfficiency(p, 120.0), 10.120, 0.0005);
  EXPECT_NEAR(LosProbability(p, 200.0), 0.7602, 0.00005);
  EXPECT_NEAR(SpectralEfficiency(p, 200.0), 6.728, 0.0005);
  EXPECT_DOUBLE_EQ(UplinkRate(p, 120.0), p.bandwidth_hz * SpectralEfficiency(p, 120.0));
}

TEST(Computation, MinFeasibleFrequencyAndInfeasibleTasks) {
  // f_min = D C / (tau_m - D / R).
  EXPECT_DOUBLE_EQ(MinFeasibleFrequency(2e6, 1000, 3.0, 2e6), 2e9 / 2.0);
  // The upload alone takes the whole deadline: infeasible.
  EXPECT_TRUE(std::isinf(MinFeasibleFrequency(2e6, 1000, 1.0, 2e6)));
  EXPECT_TRUE(std::isinf(MinFeasibleFrequency(2e6, 1000, 0.5, 2e6)));
  const SimParams p;
  EXPECT_DOUBLE_EQ(ComputeEnergy(p, 1e9, 1e6, 1000), 1e-28 * 1e18 * 1e9);
}

TEST(Computation, EveryCoveredTaskIsFeasibleAtTheDefaults) {
  // MODEL.md: T_trans <= 0.49 s within R (0.494 s exactly: 5 Mb at 10.12 Mbit/s), so every
  // deadline of at least 1 s leaves time to compute.
  const SimParams p;
  const double worst = p.task_bits_max / UplinkRate(p, p.coverage_radius_m);
  EXPECT_NEAR(worst, 0.494, 0.0005);
  EXPECT_LT(worst, p.deadline_s_min);
}

}  // namespace
}  // namespace uavmec::sim
