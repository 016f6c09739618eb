// Conversion between the learner's plain data (rl::Trajectory, rl::ActorWeights,
// rl::ExpertSamples) and the idlc-generated topic types.
//
// Outbound (Bind*): the sample's sequences point at the rl struct's storage, no copy. The rl struct
// (and the scratch, where there is one) must stay alive and unchanged until Writer::Write returns;
// the bound sample owns nothing, so never dds_sample_free it. Bind* throws std::invalid_argument
// when a value does not fit its IDL field (a sequence over its bound, a run id over
// kMaxNameLength, an episode or version past uint32, sizes inconsistent with the dimensions), so a
// bad sample never reaches dds_write.
//
// Inbound (To*): copies out of a received sample, which may be on loan. Validate first
// (CheckTrajectory etc. in validate.h): these functions trust the lengths the validator checked
// and throw std::invalid_argument only on the inconsistencies that would make them read out of
// bounds.
//
// Both sides use one column order: agent step k = t * replicas + r, as in the IDL and in
// rl::Trajectory; the per-step fields are those of UAVMEC_TRAJECTORY_STEP_FIELDS.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "rl/trajectory.h"
#include "uavmec.h"

namespace uavmec::transport {

// Per-episode arrays that rl::Trajectory keeps as floats in `episode` but the IDL stores as
// uint32 / double: they need storage of their own for the write.
struct TrajectoryScratch {
#define UAVMEC_SCRATCH_EPISODE_FIELD(index, wire) \
  std::vector<std::remove_pointer_t<decltype(uavmec_Trajectory{}.wire._buffer)>> wire;
  UAVMEC_TRAJECTORY_EPISODE_FIELDS(UAVMEC_SCRATCH_EPISODE_FIELD)
#undef UAVMEC_SCRATCH_EPISODE_FIELD
};

// rl -> DDS. `t` must be complete (Resize()d, all arrays of their dimensions). `keep` receives
// the per-episode arrays and must outlive the write, as must `t`.
void BindTrajectory(const rl::Trajectory& t, const std::string& run_id, TrajectoryScratch* keep,
                    uavmec_Trajectory* out);

// DDS -> rl (copies). Call only after CheckTrajectory(...).ok(); `slots` is RunInfo's (the IDL
// carries replicas x slots only). episode[kExtrinsicReturn] is the sum of the replica's rewards:
// the IDL does not carry it.
rl::Trajectory ToTrajectory(const uavmec_Trajectory& s, int slots);

struct WeightsScratch {
  std::vector<uint32_t> flight_shape, alloc_shape;
};

// rl -> DDS. flight_params is the flight Mlp's parameters followed by its log-std, as
// rl::ActorWeights holds them. `w` and `keep` must outlive the write.
void BindWeights(const rl::ActorWeights& w, WeightsScratch* keep, uavmec_PolicyWeights* out);

// DDS -> rl (copies). Call only after CheckPolicyWeights(...).ok(); rl::Actor::ImportWeights
// checks the parameter counts against its own layout.
rl::ActorWeights ToWeights(const uavmec_PolicyWeights& s);

// rl -> DDS. `e.count` must be at most uavmec_kMaxSteps (split larger sets before); `seq` is the
// per-uav message counter. `e` must outlive the write.
void BindExpertSamples(const rl::ExpertSamples& e, uint32_t seq, uavmec_ExpertSamples* out);

// DDS -> rl (copies). Call only after CheckExpertSamples(...).ok().
rl::ExpertSamples ToExpertSamples(const uavmec_ExpertSamples& s);

// rl -> DDS. `positions` holds x, y per replica (2 x replicas doubles) and must outlive the write.
void BindUavState(uint32_t group, uint32_t uav, uint32_t episode, uint32_t slot,
                  const std::vector<double>& positions, uavmec_UavState* out);

// Copies `src` into a fixed char array of the IDL (a process id, a run id), truncated to fit and
// always NUL-terminated.
void CopyString(char* dst, std::size_t size, const std::string& src);

// The learner's drop counts by cause (rl::LearnerCore::drops(): the core's causes and the DDS
// learner's) into LearnerStatus's dropped_* fields, each cause into exactly one field
// (uav / group / range -> dropped_range; expert_dims / expert_range / expert_non_finite /
// expert_uav -> dropped_expert; impostor / expert_impostor -> dropped_impostor). Returns the
// causes it has no field for (none for the causes this build counts; a checkpoint from another
// build may bring one), which the caller reports.
std::vector<std::string> FillDropCounters(const std::map<std::string, std::int64_t>& drops,
                                          uavmec_LearnerStatus* status);

}  // namespace uavmec::transport
