// The physics of MODEL.md section 2, as free functions named after the formulas.
#pragma once

#include "sim/params.h"

namespace uavmec::sim {

// P(v) = P_B (1 + 3v^2/U^2) + P_I (sqrt(1 + v^4/(4 v0^4)) - v^2/(2 v0^2))^(1/2) + d0 rho s A v^3 / 2
double PropulsionPower(const SimParams& p, double speed_mps);

// P_LoS = 1 / (1 + c1 exp(-c2 (theta - c1))), theta the elevation in degrees.
double LosProbability(const SimParams& p, double horizontal_m);

// g = K0^-1 d^-alpha [P_LoS mu_LoS + (1 - P_LoS) mu_NLoS]^-1, K0 = (4 pi f_c / c)^2.
double ChannelGain(const SimParams& p, double horizontal_m);

// log2(1 + P_t g / sigma^2): the rate per hertz.
double SpectralEfficiency(const SimParams& p, double horizontal_m);

// R = W log2(1 + SNR), bit/s.
double UplinkRate(const SimParams& p, double horizontal_m);

// f_min = D C / (tau_m - D / R); +infinity where the upload alone misses the deadline.
double MinFeasibleFrequency(double bits, double cycles_per_bit, double deadline_s, double rate_bps);

// E_comp = kappa f^2 D C.
inline double ComputeEnergy(const SimParams& p, double hz, double bits, double cycles_per_bit) {
  return p.kappa * hz * hz * bits * cycles_per_bit;
}

}  // namespace uavmec::sim
