// Shared by the transport tests: sample builders whose storage outlives the bound sequences.
#pragma once

#include <cstdint>
#include <cstdio>
#include <vector>

#include "transport/sequence.h"
#include "transport/validate.h"
#include "uavmec.h"

namespace uavmec::transport::testing {

// Small but not trivial dimensions: 2 UAVs, 3 replicas x 4 slots, obs 5, a1 2, a2 3.
inline RunDims SmallDims() {
  RunDims d;
  d.num_uavs = 2;
  d.obs_dim = 5;
  d.flight_dim = 2;
  d.alloc_dim = 3;
  d.slots = 4;
  d.replicas = 3;
  // The WeightsData layout below: obs -> 8 -> flight (+ 2 log-stds), obs -> 8 -> alloc.
  d.flight_params = d.obs_dim * 8 + 8 + 8 * d.flight_dim + d.flight_dim + 2;
  d.alloc_params = d.obs_dim * 8 + 8 + 8 * d.alloc_dim + d.alloc_dim;
  return d;
}

// The paper scenario's RunInfo (N = 4, obs 82, S + 1 = 5, T = 30, E = 16, one group), valid.
inline uavmec_RunInfo ValidRunInfo() {
  uavmec_RunInfo info{};
  info.protocol_version = uavmec_kProtocolVersion;
  info.num_uavs = 4;
  info.obs_dim = 82;
  info.flight_dim = 2;
  info.alloc_dim = 5;
  info.slots = 30;
  info.replicas = 16;
  info.groups = 1;
  info.flight_params = 9794;
  info.alloc_params = 9797;
  return info;
}

// Distinct, exactly representable values so that a round trip can be compared bit for bit.
inline std::vector<float> Ramp(size_t n, float start) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = start + 0.25f * static_cast<float>(i);
  return v;
}

inline std::vector<double> RampD(size_t n, double start) {
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = start + 0.5 * static_cast<double>(i);
  return v;
}

// A valid Trajectory for `dims`, uav 1 of group 7; `sample` points into the vectors.
struct TrajectoryData {
  explicit TrajectoryData(const RunDims& dims) {
    const size_t steps = dims.steps();
    obs = Ramp(steps * dims.obs_dim, 1);
    a1 = Ramp(steps * dims.flight_dim, -1);
    a2.assign(steps * dims.alloc_dim, 1.0f / dims.alloc_dim);  // a point of the simplex
    logp_flight = Ramp(steps, -3);
    logp_alloc = Ramp(steps, -2);
    reward = Ramp(steps, 10);
    reward_terms = Ramp(steps * uavmec_kNumRewardTerms, 0);
    done.assign(steps, 0);
    for (size_t e = 0; e < dims.replicas; ++e) done[(dims.slots - 1) * dims.replicas + e] = 1;
    offloads = {11, 12, 13};
    violations = {0, 1, 2};
    f_total = RampD(dims.replicas, 5);
    t_total = RampD(dims.replicas, 6);
    e_move = RampD(dims.replicas, 7000);
    e_comp = RampD(dims.replicas, 80);

    sample = uavmec_Trajectory{};
    std::snprintf(sample.run_id, sizeof(sample.run_id), "%s", "test_run");
    sample.group = 7;
    sample.uav = 1;
    sample.replicas = dims.replicas;
    sample.episode = 96;
    sample.policy_version = 4;
    sample.fragment_seq = 2;
    sample.obs_dim = dims.obs_dim;
    sample.steps = static_cast<uint32_t>(steps);
    sample.flight_dim = dims.flight_dim;
    sample.alloc_dim = dims.alloc_dim;
    BindSequence(&sample.obs, obs, uavmec_kMaxObsFloats, "obs");
    BindSequence(&sample.a1, a1, uavmec_kMaxFlightFloats, "a1");
    BindSequence(&sample.a2, a2, uavmec_kMaxAllocFloats, "a2");
    BindSequence(&sample.logp_flight, logp_flight, uavmec_kMaxSteps, "logp_flight");
    BindSequence(&sample.logp_alloc, logp_alloc, uavmec_kMaxSteps, "logp_alloc");
    BindSequence(&sample.reward, reward, uavmec_kMaxSteps, "reward");
    BindSequence(&sample.reward_terms, reward_terms, uavmec_kMaxRewardTermFloats, "reward_terms");
    BindSequence(&sample.done, done, uavmec_kMaxSteps, "done");
    BindSequence(&sample.offloads, offloads, uavmec_kMaxReplicas, "offloads");
    BindSequence(&sample.violations, violations, uavmec_kMaxReplicas, "violations");
    BindSequence(&sample.f_total, f_total, uavmec_kMaxReplicas, "f_total");
    BindSequence(&sample.t_total, t_total, uavmec_kMaxReplicas, "t_total");
    BindSequence(&sample.e_move, e_move, uavmec_kMaxReplicas, "e_move");
    BindSequence(&sample.e_comp, e_comp, uavmec_kMaxReplicas, "e_comp");
  }
  TrajectoryData(const TrajectoryData&) = delete;  // `sample` points into this object
  TrajectoryData& operator=(const TrajectoryData&) = delete;

  std::vector<float> obs, a1, a2, logp_flight, logp_alloc, reward, reward_terms;
  std::vector<uint8_t> done;
  std::vector<uint32_t> offloads, violations;
  std::vector<double> f_total, t_total, e_move, e_comp;
  uavmec_Trajectory sample;
};

// Valid PolicyWeights for `dims` (shapes obs-8-out), uav `uav`, version `version`.
struct WeightsData {
  WeightsData(const RunDims& dims, uint32_t uav, uint32_t version) {
    flight_shape = {dims.obs_dim, 8, dims.flight_dim};
    alloc_shape = {dims.obs_dim, 8, dims.alloc_dim};
    flight_params = Ramp(dims.obs_dim * 8 + 8 + 8 * dims.flight_dim + dims.flight_dim + 2, 0);
    alloc_params = Ramp(dims.obs_dim * 8 + 8 + 8 * dims.alloc_dim + dims.alloc_dim, -5);
    obs_mean = Ramp(dims.obs_dim, -1);
    obs_var = Ramp(dims.obs_dim, 1);
    sample = uavmec_PolicyWeights{};
    sample.uav = uav;
    sample.version = version;
    BindSequence(&sample.flight_shape, flight_shape, uavmec_kMaxLayerDims, "flight_shape");
    BindSequence(&sample.alloc_shape, alloc_shape, uavmec_kMaxLayerDims, "alloc_shape");
    BindSequence(&sample.flight_params, flight_params, uavmec_kMaxActorParams, "flight_params");
    BindSequence(&sample.alloc_params, alloc_params, uavmec_kMaxActorParams, "alloc_params");
    BindSequence(&sample.obs_mean, obs_mean, uavmec_kMaxObsDim, "obs_mean");
    BindSequence(&sample.obs_var, obs_var, uavmec_kMaxObsDim, "obs_var");
  }
  WeightsData(const WeightsData&) = delete;
  WeightsData& operator=(const WeightsData&) = delete;

  std::vector<uint32_t> flight_shape, alloc_shape;
  std::vector<float> flight_params, alloc_params, obs_mean, obs_var;
  uavmec_PolicyWeights sample;
};

template <typename Seq>
std::vector<SequenceElement<Seq>> ToVector(const Seq& seq) {
  const auto view = View(seq);
  return {view.begin(), view.end()};
}

}  // namespace uavmec::transport::testing
