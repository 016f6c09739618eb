#include "sim/physics.h"

#include <cmath>
#include <limits>

namespace uavmec::sim {
namespace {
double DbToLinear(double db) { return std::pow(10.0, db / 10.0); }
}  // namespace

double PropulsionPower(const SimParams& p, double v) {
  const double v2 = v * v;
  const double v0 = p.hover_induced_velocity_mps;
  const double v0_2 = v0 * v0;
  const double blade = p.blade_power_w * (1.0 + 3.0 * v2 / (p.tip_speed_mps * p.tip_speed_mps));
  const double induced =
      p.induced_power_w *
      std::sqrt(std::sqrt(1.0 + v2 * v2 / (4.0 * v0_2 * v0_2)) - v2 / (2.0 * v0_2));
  const double parasite = 0.5 * p.fuselage_drag_ratio * p.air_density * p.rotor_solidity *
                          p.rotor_disc_area_m2 * v2 * v;
  return blade + induced + parasite;
}

Channel::Channel(const SimParams& p)
    : altitude_(p.altitude_m),
      c1_(p.los_c1),
      c2_(p.los_c2),
      alpha_(p.path_loss_exponent),
      mu_los_(DbToLinear(p.mu_los_db)),
      mu_nlos_(DbToLinear(p.mu_nlos_db)),
      snr_scale_(p.sd_tx_power_w / p.noise_w),
      bandwidth_(p.bandwidth_hz) {
  const double k0_sqrt = 4.0 * kPi * p.carrier_hz / p.light_speed_mps;
  k0_ = k0_sqrt * k0_sqrt;
}

double Channel::LosProbability(double h) const {
  const double d = std::sqrt(h * h + altitude_ * altitude_);
  const double elevation_deg = (180.0 / kPi) * std::asin(altitude_ / d);
  return 1.0 / (1.0 + c1_ * std::exp(-c2_ * (elevation_deg - c1_)));
}

double Channel::Gain(double h) const {
  const double d2 = h * h + altitude_ * altitude_;
  // d^-alpha; the free-space default alpha = 2 skips the general pow.
  const double path = alpha_ == 2.0 ? d2 : std::pow(std::sqrt(d2), alpha_);
  const double p_los = LosProbability(h);
  return 1.0 / (k0_ * path * (p_los * mu_los_ + (1.0 - p_los) * mu_nlos_));
}

double Channel::SpectralEfficiency(double h) const { return std::log2(1.0 + snr_scale_ * Gain(h)); }

double Channel::Rate(double h) const { return bandwidth_ * SpectralEfficiency(h); }

double MinFeasibleFrequency(double bits, double cycles_per_bit, double deadline_s,
                            double rate_bps) {
  const double t_trans = bits / rate_bps;
  if (t_trans >= deadline_s) return std::numeric_limits<double>::infinity();
  return bits * cycles_per_bit / (deadline_s - t_trans);
}

}  // namespace uavmec::sim
