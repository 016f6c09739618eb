// Reference values of docs/model.md section 2 (Zeng, Xu, Zhang 2019; Al-Hourani et al. 2014).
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
  // docs/model.md: T_trans <= 0.49 s within R (0.494 s exactly: 5 Mb at 10.12 Mbit/s), so every
  // deadline of at least 1 s leaves time to compute.
  const SimParams p;
  const double worst = p.task_bits_max / UplinkRate(p, p.coverage_radius_m);
  EXPECT_NEAR(worst, 0.494, 0.0005);
  EXPECT_LT(worst, p.deadline_s_min);
}

// The dense-urban constants of Al-Hourani et al. (c1 = 12.08, c2 = 0.11, mu 1.6 / 23 dB) at
// 5.8 GHz, alpha = 3, H = 100 m, P_t = 0.2 W, sigma^2 = 1e-14 W, W = 2 MHz: none is a default.
SimParams DenseUrbanAlpha3() {
  SimParams p;
  p.altitude_m = 100;
  p.los_c1 = 12.08;
  p.los_c2 = 0.11;
  p.carrier_hz = 5.8e9;
  p.path_loss_exponent = 3;
  p.mu_los_db = 1.6;
  p.mu_nlos_db = 23;
  p.sd_tx_power_w = 0.2;
  p.noise_w = 1e-14;
  p.bandwidth_hz = 2e6;
  return p;
}

TEST(Channel, LosProbabilityAtOtherConstants) {
  const SimParams p = DenseUrbanAlpha3();
  // Straight below: theta = 90 deg, P = 1 / (1 + 12.08 exp(-0.11 (90 - 12.08))).
  EXPECT_NEAR(LosProbability(p, 0.0), 0.9977162470810939, 1e-13);
  // h = H: theta = 45 deg, P = 1 / (1 + 12.08 exp(-0.11 x 32.92)).
  EXPECT_NEAR(LosProbability(p, 100.0), 0.75577408193864573, 1e-13);
  // h = 3H: theta = atan(1/3) = 18.4349 deg.
  EXPECT_NEAR(LosProbability(p, 300.0), 0.14276565469814771, 1e-13);
  // Where the elevation equals c1 degrees the exponent vanishes: P = 1 / (1 + c1).
  const double h_c1 = 100.0 / std::tan(12.08 * 3.14159265358979323846 / 180.0);
  EXPECT_NEAR(LosProbability(p, h_c1), 1.0 / 13.08, 1e-13);
  // The altitude enters the elevation: at H = 200 m and h = 200 m, theta = 45 deg again.
  SimParams high = p;
  high.altitude_m = 200;
  EXPECT_NEAR(LosProbability(high, 200.0), 0.75577408193864573, 1e-13);
}

TEST(Channel, GainAndRateAtExponent3AndOtherConstants) {
  const SimParams p = DenseUrbanAlpha3();
  // g = K0^-1 d^-3 [P mu_LoS + (1 - P) mu_NLoS]^-1, K0 = (4 pi 5.8e9 / 3e8)^2 = 59024.62,
  // mu_LoS = 10^0.16 = 1.44544, mu_NLoS = 10^2.3 = 199.526 (computed to 30 digits elsewhere).
  const double h[3] = {0.0, 100.0, 300.0};
  const double gain[3] = {8.927187744927623e-12, 1.2022685569029126e-13, 3.1285534187354668e-15};
  const double se[3] = {7.4881916621391409, 1.7674586604950302, 0.087559336838954087};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(ChannelGain(p, h[i]) / gain[i], 1.0, 1e-12) << "h = " << h[i];
    EXPECT_NEAR(SpectralEfficiency(p, h[i]), se[i], 1e-12) << "h = " << h[i];
    EXPECT_NEAR(UplinkRate(p, h[i]), 2e6 * se[i], 2e6 * 1e-12) << "h = " << h[i];
  }
  // Raising alpha from 2 to 3 divides the gain by d exactly.
  SimParams alpha2 = p;
  alpha2.path_loss_exponent = 2;
  EXPECT_NEAR(
      ChannelGain(p, 300.0) * std::sqrt(300.0 * 300.0 + 100.0 * 100.0) / ChannelGain(alpha2, 300.0),
      1.0, 1e-13);
}

TEST(Channel, GainIsThePowerLawWhenK0AndTheFadingFactorAreOne) {
  // f_c = c / (4 pi) makes K0 = 1 and mu_LoS = mu_NLoS = 0 dB makes the bracket 1 whatever
  // P_LoS is, so g = d^-alpha: with H = 100 m, d = 100 below the UAV and 100 sqrt 2 at h = 100.
  SimParams p;
  p.altitude_m = 100;
  p.carrier_hz = 3e8 / (4 * 3.14159265358979323846);
  p.mu_los_db = p.mu_nlos_db = 0;
  // Exponents below 2 too (the config takes any positive alpha): 2 is only a fast path.
  const double alphas[6] = {1, 1.5, 2, 2.5, 3, 4};
  const double below[6] = {1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-8};
  // (2e4)^(-alpha / 2): 1 / (100 sqrt 2), 1 / (1000 x 2^0.75), 1 / 2e4, 2e4^-1.25,
  // 1 / (2e4 x 100 sqrt 2), 1 / 4e8.
  const double at100[6] = {7.071067811865475244e-3, 5.946035575013605334e-4, 5e-5,
                           4.204482076268572715e-6, 3.535533905932737622e-7, 2.5e-9};
  for (int i = 0; i < 6; ++i) {
    p.path_loss_exponent = alphas[i];
    EXPECT_NEAR(ChannelGain(p, 0.0) / below[i], 1.0, 1e-12) << "alpha = " << alphas[i];
    EXPECT_NEAR(ChannelGain(p, 100.0) / at100[i], 1.0, 1e-12) << "alpha = " << alphas[i];
  }
  // SNR = P_t g / sigma^2 = 0.255 x 1e-6 / 1e-9 = 255 at alpha = 3: log2(256) = 8 bit/s/Hz.
  p.path_loss_exponent = 3;
  p.sd_tx_power_w = 0.255;
  p.noise_w = 1e-9;
  p.bandwidth_hz = 3e6;
  EXPECT_NEAR(SpectralEfficiency(p, 0.0), 8.0, 1e-12);
  EXPECT_NEAR(UplinkRate(p, 0.0), 24e6, 1e-5);
}

TEST(PropulsionPower, OtherParameterSet) {
  // P_B = 50, P_I = 100, U_tip = 100, v0 = 5, d0 = 0.5, rho = 1.2, s = 0.04, A = 0.6:
  //   P(0)  = P_B + P_I = 150;
  //   P(5)  = 50 (1 + 3 x 25 / 1e4) + 100 sqrt(sqrt(5/4) - 1/2) + 0.5 x 0.0144 x 125
  //         = 50.375 + 78.615137776 + 0.9 = 129.890137776;
  //   P(20) = 50 x 1.12 + 100 sqrt(sqrt(65) - 8) + 0.0072 x 8000 = 56 + 24.951502620 + 57.6.
  SimParams p;
  p.blade_power_w = 50;
  p.induced_power_w = 100;
  p.tip_speed_mps = 100;
  p.hover_induced_velocity_mps = 5;
  p.fuselage_drag_ratio = 0.5;
  p.air_density = 1.2;
  p.rotor_solidity = 0.04;
  p.rotor_disc_area_m2 = 0.6;
  EXPECT_NEAR(PropulsionPower(p, 0.0), 150.0, 1e-12);
  EXPECT_NEAR(PropulsionPower(p, 5.0), 129.89013777574233, 1e-11);
  EXPECT_NEAR(PropulsionPower(p, 12.0), 105.67127761823758, 1e-11);
  EXPECT_NEAR(PropulsionPower(p, 20.0), 138.55150261979219, 1e-11);
}

TEST(Computation, DelayAndEnergyFormulasAtOtherConstants) {
  // D = 3 Mb, C = 800 cycles/bit, tau_m = 1.5 s, R = 6 Mbit/s: T_trans = 0.5 s, so
  // f_min = 2.4e9 / (1.5 - 0.5) = 2.4 GHz.
  EXPECT_NEAR(MinFeasibleFrequency(3e6, 800, 1.5, 6e6), 2.4e9, 1e-3);
  // tau_m = 0.75 s leaves 0.25 s: f_min = 9.6 GHz.
  EXPECT_NEAR(MinFeasibleFrequency(3e6, 800, 0.75, 6e6), 9.6e9, 1e-3);
  // T_trans = tau_m exactly, and beyond: infeasible.
  EXPECT_TRUE(std::isinf(MinFeasibleFrequency(3e6, 800, 0.5, 6e6)));
  EXPECT_TRUE(std::isinf(MinFeasibleFrequency(3e6, 800, 0.4, 6e6)));
  // E_comp = kappa f^2 D C = 5e-27 x 9e18 x 3e6 x 800 = 108 J.
  SimParams p;
  p.kappa = 5e-27;
  EXPECT_NEAR(ComputeEnergy(p, 3e9, 3e6, 800), 108.0, 1e-12);
}

}  // namespace
}  // namespace uavmec::sim
