#include "sim/physics.h"

#include <cmath>
#include <limits>

namespace uavmec::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;
double DbToLinear(double db) { return std::pow(10.0, db / 10.0); }
}  // namespace

double PropulsionPower(const SimParams& p, double v) {
  const double v2 = v * v;
  const double v0 = p.hover_induced_velocity_mps;
  const double v0_2 = v0 * v0;
  const double blade = p.blade_power_w * (1.0 + 3.0 * v2 / (p.tip_speed_mps * p.tip_speed_mps));
  const double induced =
      p.induced_power_w * std::sqrt(std::sqrt(1.0 + v2 * v2 / (4.0 * v0_2 * v0_2)) - v2 / (2.0 * v0_2));
  const double parasite =
      0.5 * p.fuselage_drag_ratio * p.air_density * p.rotor_solidity * p.rotor_disc_area_m2 * v2 * v;
  return blade + induced + parasite;
}

double LosProbability(const SimParams& p, double h) {
  const double d = std::hypot(h, p.altitude_m);
  const double elevation_deg = (180.0 / kPi) * std::asin(p.altitude_m / d);
  return 1.0 / (1.0 + p.los_c1 * std::exp(-p.los_c2 * (elevation_deg - p.los_c1)));
}

double ChannelGain(const SimParams& p, double h) {
  const double d = std::hypot(h, p.altitude_m);
  const double k0_sqrt = 4.0 * kPi * p.carrier_hz / p.light_speed_mps;
  const double p_los = LosProbability(p, h);
  const double excess = p_los * DbToLinear(p.mu_los_db) + (1.0 - p_los) * DbToLinear(p.mu_nlos_db);
  return 1.0 / (k0_sqrt * k0_sqrt * std::pow(d, p.path_loss_exponent) * excess);
}

double SpectralEfficiency(const SimParams& p, double h) {
  return std::log2(1.0 + p.sd_tx_power_w * ChannelGain(p, h) / p.noise_w);
}

double UplinkRate(const SimParams& p, double h) { return p.bandwidth_hz * SpectralEfficiency(p, h); }

double MinFeasibleFrequency(double bits, double cycles_per_bit, double deadline_s, double rate_bps) {
  const double t_trans = bits / rate_bps;
  if (t_trans >= deadline_s) return std::numeric_limits<double>::infinity();
  return bits * cycles_per_bit / (deadline_s - t_trans);
}

}  // namespace uavmec::sim
