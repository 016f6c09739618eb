// The physics of docs/model.md section 2, as functions named after the formulas.
#pragma once

#include "sim/params.h"

namespace uavmec::sim {

inline constexpr double kPi = 3.14159265358979323846;

// P(v) = P_B (1 + 3v^2/U^2) + P_I (sqrt(1 + v^4/(4 v0^4)) - v^2/(2 v0^2))^(1/2) + d0 rho s A v^3 /
// 2
double PropulsionPower(const SimParams& p, double speed_mps);

// The air-to-ground channel (Al-Hourani et al. 2014) with its constants worked out once, since
// the simulator evaluates it for K SDs every slot.
class Channel {
 public:
  explicit Channel(const SimParams& p);
  // P_LoS = 1 / (1 + c1 exp(-c2 (theta - c1))), theta = (180/pi) asin(H / d) in degrees.
  double LosProbability(double horizontal_m) const;
  // g = K0^-1 d^-alpha [P_LoS mu_LoS + (1 - P_LoS) mu_NLoS]^-1, K0 = (4 pi f_c / c)^2.
  double Gain(double horizontal_m) const;
  // log2(1 + P_t g / sigma^2), the rate per hertz.
  double SpectralEfficiency(double horizontal_m) const;
  // R = W log2(1 + P_t g / sigma^2), bit/s.
  double Rate(double horizontal_m) const;

 private:
  double altitude_, c1_, c2_, k0_, alpha_, mu_los_, mu_nlos_, snr_scale_, bandwidth_;
};

inline double LosProbability(const SimParams& p, double h) { return Channel(p).LosProbability(h); }
inline double ChannelGain(const SimParams& p, double h) { return Channel(p).Gain(h); }
inline double SpectralEfficiency(const SimParams& p, double h) {
  return Channel(p).SpectralEfficiency(h);
}
inline double UplinkRate(const SimParams& p, double h) { return Channel(p).Rate(h); }

// f_min = D C / (tau_m - D / R); +infinity where the upload alone misses the deadline.
double MinFeasibleFrequency(double bits, double cycles_per_bit, double deadline_s, double rate_bps);

// E_comp = kappa f^2 D C.
inline double ComputeEnergy(const SimParams& p, double hz, double bits, double cycles_per_bit) {
  return p.kappa * hz * hz * bits * cycles_per_bit;
}

}  // namespace uavmec::sim
