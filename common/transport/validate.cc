#include "transport/validate.h"

#include "rl/trajectory.h"

namespace uavmec::transport {

const char* RejectCauseName(RejectCause cause) {
  switch (cause) {
    case RejectCause::kNone:
      return "ok";
    case RejectCause::kDims:
      return "dims";
    case RejectCause::kRange:
      return "range";
    case RejectCause::kNonFinite:
      return "non_finite";
  }
  return "unknown";
}

SampleCheck& SampleCheck::Fail(RejectCause cause, std::string_view field, std::string_view detail) {
  if (!ok()) return *this;
  cause_ = cause;
  message_.assign(field);
  message_ += ": ";
  message_ += detail;
  return *this;
}

SampleCheck& SampleCheck::Equal(std::string_view field, uint64_t value, uint64_t expected) {
  if (!ok() || value == expected) return *this;
  return Fail(RejectCause::kDims, field,
              std::to_string(value) + ", expected " + std::to_string(expected));
}

SampleCheck& SampleCheck::Dim(std::string_view field, uint64_t value, uint64_t max) {
  if (!ok() || (value >= 1 && value <= max)) return *this;
  return Fail(RejectCause::kDims, field,
              std::to_string(value) + " outside [1, " + std::to_string(max) + "]");
}

SampleCheck& SampleCheck::Below(std::string_view field, uint64_t value, uint64_t limit) {
  if (!ok() || value < limit) return *this;
  return Fail(RejectCause::kRange, field,
              std::to_string(value) + " not below " + std::to_string(limit));
}

RunDims RunDims::FromRunInfo(const uavmec_RunInfo& info) {
  RunDims d;
  d.num_uavs = info.num_uavs;
  d.obs_dim = info.obs_dim;
  d.flight_dim = info.flight_dim;
  d.alloc_dim = info.alloc_dim;
  d.slots = info.slots;
  d.replicas = info.replicas;
  d.actor_kind = info.actor_kind;
  d.flight_params = info.flight_params;
  d.alloc_params = info.alloc_params;
  return d;
}

SampleCheck CheckRunInfo(const uavmec_RunInfo& info) {
  SampleCheck c;
  c.Equal("protocol_version", info.protocol_version, uavmec_kProtocolVersion)
      .Dim("num_uavs", info.num_uavs, uavmec_kMaxUavs)
      .Dim("obs_dim", info.obs_dim, uavmec_kMaxObsDim)
      .Dim("flight_dim", info.flight_dim, uavmec_kMaxFlightDim)
      .Dim("alloc_dim", info.alloc_dim, uavmec_kMaxAllocDim)
      .Dim("slots", info.slots, uavmec_kMaxSlots)
      .Dim("replicas", info.replicas, uavmec_kMaxReplicas)
      .Dim("slots x replicas", uint64_t{info.slots} * info.replicas, uavmec_kMaxSteps)
      .Below("sync_lag", info.sync_lag, 2)
      .Below("actor_kind", info.actor_kind, 2)
      .Dim("flight_params", info.flight_params, uavmec_kMaxActorParams)
      .Dim("alloc_params", info.alloc_params, uavmec_kMaxActorParams)
      .Dim("groups", info.groups, uavmec_kMaxGroups);
  return c;
}

// float32 simplex points renormalised in double sum to 1 within a few ulps; 1e-3 leaves room for
// any sender's rounding while still refusing what is not an allocation.
constexpr double kSimplexTolerance = 1e-3;

SampleCheck CheckTrajectory(const uavmec_Trajectory& t, const RunDims& dims,
                            const ObservationBounds& bounds) {
  SampleCheck c;
  c.Below("uav", t.uav, dims.num_uavs)
      .Equal("replicas", t.replicas, dims.replicas)
      .Equal("obs_dim", t.obs_dim, dims.obs_dim)
      .Equal("flight_dim", t.flight_dim, dims.flight_dim)
      .Equal("alloc_dim", t.alloc_dim, dims.alloc_dim)
      .Equal("steps", t.steps, dims.steps());
  if (!c.ok()) return c;
  // The dims now equal RunInfo's, which CheckRunInfo bounded, so these products cannot overflow.
  const uint64_t steps = t.steps;
  const rl::StepDims step_dims{static_cast<int>(t.obs_dim), static_cast<int>(t.flight_dim),
                               static_cast<int>(t.alloc_dim)};
#define UAVMEC_CHECK_STEP_LENGTH(name, wire, type, width, rule) \
  c.Length(#wire, t.wire, steps* step_dims.Width(width));
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_CHECK_STEP_LENGTH)
#undef UAVMEC_CHECK_STEP_LENGTH
#define UAVMEC_CHECK_EPISODE_LENGTH(index, wire) c.Length(#wire, t.wire, t.replicas);
  UAVMEC_TRAJECTORY_EPISODE_FIELDS(UAVMEC_CHECK_EPISODE_LENGTH)
#undef UAVMEC_CHECK_EPISODE_LENGTH
#define UAVMEC_CHECK_STEP_VALUES(name, wire, type, width, rule)                                  \
  switch (rule) {                                                                                \
    case rl::StepRule::kFinite:                                                                  \
      c.Finite(#wire, t.wire);                                                                   \
      break;                                                                                     \
    case rl::StepRule::kSimplex:                                                                 \
      c.Finite(#wire, t.wire).Simplex(#wire, t.wire, step_dims.Width(width), kSimplexTolerance); \
      break;                                                                                     \
    case rl::StepRule::kFlag:                                                                    \
      c.Flags(#wire, t.wire);                                                                    \
      break;                                                                                     \
  }
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_CHECK_STEP_VALUES)
#undef UAVMEC_CHECK_STEP_VALUES
#define UAVMEC_CHECK_EPISODE_VALUES(index, wire) c.Finite(#wire, t.wire);
  UAVMEC_TRAJECTORY_EPISODE_FIELDS(UAVMEC_CHECK_EPISODE_VALUES)
#undef UAVMEC_CHECK_EPISODE_VALUES
  if (bounds.lo.size() == t.obs_dim) {
    c.WithinRows("obs", t.obs, bounds.lo, bounds.hi, kObservationTolerance);
  }
  return c;
}

namespace {

// A layer-width list from `input` to `output`.
void CheckShape(SampleCheck* c, std::string_view field, const dds_sequence_uint32& shape,
                uint32_t input, uint32_t output) {
  if (!c->ok()) return;
  const auto widths = View(shape);
  if (widths.size < 2) {
    c->Fail(RejectCause::kDims, field, "fewer than 2 widths");
  } else if (widths[0] != input || widths[widths.size - 1] != output) {
    c->Fail(RejectCause::kDims, field,
            "widths " + std::to_string(widths[0]) + "..." +
                std::to_string(widths[widths.size - 1]) + ", expected " + std::to_string(input) +
                "..." + std::to_string(output));
  }
}

}  // namespace

SampleCheck CheckPolicyWeights(const uavmec_PolicyWeights& w, const RunDims& dims) {
  SampleCheck c;
  c.Below("uav", w.uav, dims.num_uavs).Equal("actor_kind", w.actor_kind, dims.actor_kind);
  CheckShape(&c, "flight_shape", w.flight_shape, dims.obs_dim, dims.flight_dim);
  CheckShape(&c, "alloc_shape", w.alloc_shape, dims.obs_dim, dims.alloc_dim);
  c.Length("flight_params", w.flight_params, dims.flight_params)
      .Length("alloc_params", w.alloc_params, dims.alloc_params)
      .Length("obs_mean", w.obs_mean, dims.obs_dim)
      .Length("obs_var", w.obs_var, dims.obs_dim)
      .Finite("flight_params", w.flight_params)
      .Finite("alloc_params", w.alloc_params)
      .Finite("obs_mean", w.obs_mean)
      .Finite("obs_var", w.obs_var);
  if (!c.ok()) return c;
  const auto var = View(w.obs_var);
  for (size_t i = 0; i < var.size; ++i) {
    if (var[i] < 0) return c.Fail(RejectCause::kRange, "obs_var", "negative variance");
  }
  return c;
}

SampleCheck CheckExpertSamples(const uavmec_ExpertSamples& e, const RunDims& dims,
                               const ObservationBounds& bounds) {
  SampleCheck c;
  c.Below("uav", e.uav, dims.num_uavs)
      .Equal("obs_dim", e.obs_dim, dims.obs_dim)
      .Equal("flight_dim", e.flight_dim, dims.flight_dim)
      .Equal("alloc_dim", e.alloc_dim, dims.alloc_dim)
      .Dim("count", e.count, uavmec_kMaxSteps);
  if (!c.ok()) return c;
  const uint64_t count = e.count;
  c.Length("obs", e.obs, count * e.obs_dim)
      .Length("a1", e.a1, count * e.flight_dim)
      .Length("a2", e.a2, count * e.alloc_dim)
      .Finite("obs", e.obs)
      .Finite("a1", e.a1)
      .Finite("a2", e.a2)
      .Within("a1", e.a1, -1.0, 1.0)
      .Simplex("a2", e.a2, e.alloc_dim, kSimplexTolerance);
  if (bounds.lo.size() == e.obs_dim) {
    c.WithinRows("obs", e.obs, bounds.lo, bounds.hi, kObservationTolerance);
  }
  return c;
}

SampleCheck CheckUavState(const uavmec_UavState& s, const RunDims& dims) {
  SampleCheck c;
  c.Below("uav", s.uav, dims.num_uavs)
      .Equal("replicas", s.replicas, dims.replicas)
      .Below("slot", s.slot, uint64_t{dims.slots} + 1)
      .Length("positions", s.positions, uint64_t{2} * s.replicas)
      .Finite("positions", s.positions);
  return c;
}

SampleCheck CheckUavState(const uavmec_UavState& s, const RunDims& dims, const Box& box) {
  SampleCheck c = CheckUavState(s, dims);
  if (!c.ok()) return c;
  const auto p = View(s.positions);
  for (size_t i = 0; i + 1 < p.size; i += 2) {
    if (!(p[i] >= box.x0 && p[i] <= box.x1 && p[i + 1] >= box.y0 && p[i + 1] <= box.y1)) {
      return c.Fail(RejectCause::kRange, "positions",
                    "replica " + std::to_string(i / 2) + " at (" + std::to_string(p[i]) + ", " +
                        std::to_string(p[i + 1]) + ") outside its sub-area");
    }
  }
  return c;
}

}  // namespace uavmec::transport
