#include "transport/convert.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "transport/sequence.h"

namespace uavmec::transport {

namespace {

// A non-negative integer that must fit an IDL uint32 field.
template <typename Int>
uint32_t ToU32(Int value, const char* field) {
  if (value < 0 || static_cast<uint64_t>(value) > std::numeric_limits<uint32_t>::max()) {
    throw std::invalid_argument(std::string(field) + ": " + std::to_string(value) +
                                " does not fit uint32");
  }
  return static_cast<uint32_t>(value);
}

// A vector that must hold exactly `expected` elements (an rl struct whose arrays disagree with
// its own dimensions would otherwise send a sample every reader drops as kDims).
template <typename V>
void ExpectSize(const V& v, size_t expected, const char* field) {
  if (v.size() != expected) {
    throw std::invalid_argument(std::string(field) + ": " + std::to_string(v.size()) +
                                " elements, expected " + std::to_string(expected));
  }
}

template <typename Seq>
void CopyOut(const Seq& seq, std::vector<SequenceElement<Seq>>* out) {
  const auto view = View(seq);
  out->assign(view.begin(), view.end());
}

template <typename Seq, typename T>
void CopyOutAs(const Seq& seq, std::vector<T>* out) {
  const auto view = View(seq);
  out->assign(view.begin(), view.end());
}

}  // namespace

namespace {

// The IDL's upper bound on a per-step sequence of this width.
size_t StepFieldBound(rl::StepWidth width) {
  switch (width) {
    case rl::StepWidth::kObs:
      return uavmec_kMaxObsFloats;
    case rl::StepWidth::kFlight:
      return uavmec_kMaxFlightFloats;
    case rl::StepWidth::kAlloc:
      return uavmec_kMaxAllocFloats;
    case rl::StepWidth::kOne:
      return uavmec_kMaxSteps;
    case rl::StepWidth::kRewardTerms:
      return uavmec_kMaxRewardTermFloats;
  }
  return 0;
}

// A per-episode figure as the wire holds it: counts as integers (exact in float up to 2^24, far
// beyond an episode's offloads), the rest as they are.
template <typename Wire>
Wire EpisodeFigureToWire(float value) {
  if constexpr (std::is_integral_v<Wire>) {
    return static_cast<Wire>(std::lround(value));
  } else {
    return static_cast<Wire>(value);
  }
}

}  // namespace

void BindTrajectory(const rl::Trajectory& t, const std::string& run_id, TrajectoryScratch* keep,
                    uavmec_Trajectory* out) {
  if (run_id.size() > uavmec_kMaxNameLength) {
    throw std::invalid_argument("run_id: longer than " + std::to_string(uavmec_kMaxNameLength));
  }
  const size_t n = static_cast<size_t>(t.agent_steps());
  const size_t e = static_cast<size_t>(t.replicas);
#define UAVMEC_EXPECT_STEP_FIELD(name, wire, type, width, rule) \
  ExpectSize(t.name, n* t.Width(width), #wire);
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_EXPECT_STEP_FIELD)
#undef UAVMEC_EXPECT_STEP_FIELD
  ExpectSize(t.episode, e * rl::kNumEpisodeFields, "episode");

  *out = uavmec_Trajectory{};
  std::memcpy(out->run_id, run_id.data(), run_id.size());
  out->run_id[run_id.size()] = '\0';
  out->group = ToU32(t.group, "group");
  out->uav = ToU32(t.uav, "uav");
  out->replicas = ToU32(t.replicas, "replicas");
  out->episode = ToU32(t.first_episode, "episode");
  out->policy_version = ToU32(t.policy_version, "policy_version");
  out->fragment_seq = ToU32(t.fragment_seq, "fragment_seq");
  out->fallback_slots = static_cast<uint32_t>(t.fallback_slots);
  out->obs_dim = ToU32(t.obs_dim, "obs_dim");
  out->steps = ToU32(t.agent_steps(), "steps");
  out->flight_dim = ToU32(t.flight_dim, "flight_dim");
  out->alloc_dim = ToU32(t.alloc_dim, "alloc_dim");

#define UAVMEC_BIND_STEP_FIELD(name, wire, type, width, rule) \
  BindSequence(&out->wire, t.name, StepFieldBound(width), #wire);
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_BIND_STEP_FIELD)
#undef UAVMEC_BIND_STEP_FIELD
#define UAVMEC_BIND_EPISODE_FIELD(index, wire)                                      \
  keep->wire.resize(e);                                                             \
  for (size_t r = 0; r < e; ++r) {                                                  \
    keep->wire[r] = EpisodeFigureToWire<typename decltype(keep->wire)::value_type>( \
        t.episode[r * rl::kNumEpisodeFields + index]);                              \
  }                                                                                 \
  BindSequence(&out->wire, keep->wire, uavmec_kMaxReplicas, #wire);
  UAVMEC_TRAJECTORY_EPISODE_FIELDS(UAVMEC_BIND_EPISODE_FIELD)
#undef UAVMEC_BIND_EPISODE_FIELD
}

rl::Trajectory ToTrajectory(const uavmec_Trajectory& s, int slots) {
  if (slots <= 0 || s.replicas == 0 ||
      uint64_t{s.replicas} * static_cast<uint64_t>(slots) != s.steps) {
    throw std::invalid_argument("Trajectory: steps " + std::to_string(s.steps) +
                                " is not replicas " + std::to_string(s.replicas) + " x slots " +
                                std::to_string(slots));
  }
  rl::Trajectory t;
  t.group = static_cast<int>(s.group);
  t.uav = static_cast<int>(s.uav);
  t.replicas = static_cast<int>(s.replicas);
  t.slots = slots;
  t.obs_dim = static_cast<int>(s.obs_dim);
  t.flight_dim = static_cast<int>(s.flight_dim);
  t.alloc_dim = static_cast<int>(s.alloc_dim);
  t.first_episode = s.episode;
  t.policy_version = s.policy_version;
  t.fragment_seq = s.fragment_seq;
  t.fallback_slots = static_cast<int>(std::min<uint32_t>(s.fallback_slots, s.steps));
#define UAVMEC_COPY_STEP_FIELD(name, wire, type, width, rule) CopyOut(s.wire, &t.name);
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_COPY_STEP_FIELD)
#undef UAVMEC_COPY_STEP_FIELD

  const size_t e = s.replicas;
  if (t.reward.size() != s.steps) {
    throw std::invalid_argument("Trajectory: reward length disagrees with steps");
  }
  t.episode.assign(e * rl::kNumEpisodeFields, 0.0f);
#define UAVMEC_COPY_EPISODE_FIELD(index, wire)                                             \
  {                                                                                        \
    const auto figures = View(s.wire);                                                     \
    if (figures.size != e) {                                                               \
      throw std::invalid_argument("Trajectory: " #wire " length disagrees with replicas"); \
    }                                                                                      \
    for (size_t r = 0; r < e; ++r)                                                         \
      t.episode[r * rl::kNumEpisodeFields + index] = static_cast<float>(figures[r]);       \
  }
  UAVMEC_TRAJECTORY_EPISODE_FIELDS(UAVMEC_COPY_EPISODE_FIELD)
#undef UAVMEC_COPY_EPISODE_FIELD
  for (size_t r = 0; r < e; ++r) {
    double sum = 0;
    for (int slot = 0; slot < slots; ++slot) sum += t.reward[slot * e + r];
    t.episode[r * rl::kNumEpisodeFields + rl::kExtrinsicReturn] = static_cast<float>(sum);
  }
  return t;
}

void BindWeights(const rl::ActorWeights& w, WeightsScratch* keep, uavmec_PolicyWeights* out) {
  *out = uavmec_PolicyWeights{};
  out->uav = ToU32(w.uav, "uav");
  out->version = ToU32(w.version, "version");
  out->actor_kind = static_cast<uint32_t>(w.kind);
  keep->flight_shape.clear();
  keep->alloc_shape.clear();
  for (int s : w.flight_sizes) keep->flight_shape.push_back(ToU32(s, "flight_shape"));
  for (int s : w.alloc_sizes) keep->alloc_shape.push_back(ToU32(s, "alloc_shape"));
  BindSequence(&out->flight_shape, keep->flight_shape, uavmec_kMaxLayerDims, "flight_shape");
  BindSequence(&out->alloc_shape, keep->alloc_shape, uavmec_kMaxLayerDims, "alloc_shape");
  BindSequence(&out->flight_params, w.flight, uavmec_kMaxActorParams, "flight_params");
  BindSequence(&out->alloc_params, w.alloc, uavmec_kMaxActorParams, "alloc_params");
  BindSequence(&out->obs_mean, w.obs_mean, uavmec_kMaxObsDim, "obs_mean");
  BindSequence(&out->obs_var, w.obs_var, uavmec_kMaxObsDim, "obs_var");
}

rl::ActorWeights ToWeights(const uavmec_PolicyWeights& s) {
  rl::ActorWeights w;
  w.kind = static_cast<rl::ActorKind>(s.actor_kind);
  w.uav = static_cast<int>(s.uav);
  w.version = s.version;
  CopyOutAs(s.flight_shape, &w.flight_sizes);
  CopyOutAs(s.alloc_shape, &w.alloc_sizes);
  CopyOut(s.flight_params, &w.flight);
  CopyOut(s.alloc_params, &w.alloc);
  CopyOut(s.obs_mean, &w.obs_mean);
  CopyOut(s.obs_var, &w.obs_var);
  return w;
}

void BindExpertSamples(const rl::ExpertSamples& e, uint32_t seq, uavmec_ExpertSamples* out) {
  if (e.count < 0 || static_cast<uint64_t>(e.count) > uavmec_kMaxSteps) {
    throw std::invalid_argument("ExpertSamples: count " + std::to_string(e.count) +
                                " outside [0, " + std::to_string(uavmec_kMaxSteps) + "]");
  }
  const size_t n = static_cast<size_t>(e.count);
  ExpectSize(e.obs, n * e.obs_dim, "obs");
  ExpectSize(e.flight, n * e.flight_dim, "a1");
  ExpectSize(e.alloc, n * e.alloc_dim, "a2");
  *out = uavmec_ExpertSamples{};
  out->uav = ToU32(e.uav, "uav");
  out->seq = seq;
  out->count = static_cast<uint32_t>(n);
  out->obs_dim = ToU32(e.obs_dim, "obs_dim");
  out->flight_dim = ToU32(e.flight_dim, "flight_dim");
  out->alloc_dim = ToU32(e.alloc_dim, "alloc_dim");
  BindSequence(&out->obs, e.obs, uavmec_kMaxObsFloats, "obs");
  BindSequence(&out->a1, e.flight, uavmec_kMaxFlightFloats, "a1");
  BindSequence(&out->a2, e.alloc, uavmec_kMaxAllocFloats, "a2");
}

rl::ExpertSamples ToExpertSamples(const uavmec_ExpertSamples& s) {
  rl::ExpertSamples e;
  e.uav = static_cast<int>(s.uav);
  e.count = static_cast<int>(s.count);
  e.obs_dim = static_cast<int>(s.obs_dim);
  e.flight_dim = static_cast<int>(s.flight_dim);
  e.alloc_dim = static_cast<int>(s.alloc_dim);
  CopyOut(s.obs, &e.obs);
  CopyOut(s.a1, &e.flight);
  CopyOut(s.a2, &e.alloc);
  return e;
}

void BindUavState(uint32_t group, uint32_t uav, uint32_t episode, uint32_t slot,
                  const std::vector<double>& positions, uavmec_UavState* out) {
  if (positions.size() % 2 != 0) {
    throw std::invalid_argument("UavState: odd number of position floats " +
                                std::to_string(positions.size()));
  }
  *out = uavmec_UavState{};
  out->group = group;
  out->uav = uav;
  out->episode = episode;
  out->slot = slot;
  out->replicas = static_cast<uint32_t>(positions.size() / 2);
  BindSequence(&out->positions, positions, uavmec_kMaxPositionFloats, "positions");
}

void CopyString(char* dst, std::size_t size, const std::string& src) {
  const std::size_t n = std::min(size - 1, src.size());
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

std::vector<std::string> FillDropCounters(const std::map<std::string, std::int64_t>& drops,
                                          uavmec_LearnerStatus* status) {
  static const std::map<std::string, uint32_t uavmec_LearnerStatus::*> field = {
      {"stale", &uavmec_LearnerStatus::dropped_stale},
      {"future", &uavmec_LearnerStatus::dropped_future},
      {"dims", &uavmec_LearnerStatus::dropped_dims},
      {"range", &uavmec_LearnerStatus::dropped_range},
      {"uav", &uavmec_LearnerStatus::dropped_range},
      {"group", &uavmec_LearnerStatus::dropped_range},
      {"non_finite", &uavmec_LearnerStatus::dropped_non_finite},
      {"run", &uavmec_LearnerStatus::dropped_run},
      {"incomplete_world", &uavmec_LearnerStatus::dropped_incomplete_world},
      {"duplicate", &uavmec_LearnerStatus::dropped_duplicate},
      {"impostor", &uavmec_LearnerStatus::dropped_impostor},
      {"expert_impostor", &uavmec_LearnerStatus::dropped_impostor},
      {"expert_dims", &uavmec_LearnerStatus::dropped_expert},
      {"expert_range", &uavmec_LearnerStatus::dropped_expert},
      {"expert_non_finite", &uavmec_LearnerStatus::dropped_expert},
      {"expert_uav", &uavmec_LearnerStatus::dropped_expert},
      {"expert_overflow", &uavmec_LearnerStatus::dropped_expert_overflow},
  };
  for (const auto& [cause, member] : field) status->*member = 0;
  std::vector<std::string> unknown;
  for (const auto& [cause, n] : drops) {
    const auto it = field.find(cause);
    if (it == field.end()) {
      unknown.push_back(cause);
      continue;
    }
    // A uint32 counter saturates rather than wraps.
    const std::int64_t sum = static_cast<std::int64_t>(status->*(it->second)) + n;
    status->*(it->second) = static_cast<uint32_t>(std::min<std::int64_t>(sum, UINT32_MAX));
  }
  return unknown;
}

}  // namespace uavmec::transport
