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

void BindTrajectory(const rl::Trajectory& t, const std::string& run_id, TrajectoryScratch* keep,
                    uavmec_Trajectory* out) {
  if (run_id.size() > uavmec_kMaxNameLength) {
    throw std::invalid_argument("run_id: longer than " + std::to_string(uavmec_kMaxNameLength));
  }
  const size_t n = static_cast<size_t>(t.num_steps());
  const size_t e = static_cast<size_t>(t.replicas);
  ExpectSize(t.obs, n * t.obs_dim, "obs");
  ExpectSize(t.a1, n * t.flight_dim, "a1");
  ExpectSize(t.a2, n * t.alloc_dim, "a2");
  ExpectSize(t.logp_flight, n, "logp_flight");
  ExpectSize(t.logp_alloc, n, "logp_alloc");
  ExpectSize(t.reward, n, "reward");
  ExpectSize(t.terms, n * rl::kNumRawRewardTerms, "terms");
  ExpectSize(t.done, n, "done");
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
  out->obs_dim = ToU32(t.obs_dim, "obs_dim");
  out->steps = ToU32(t.num_steps(), "steps");
  out->flight_dim = ToU32(t.flight_dim, "flight_dim");
  out->alloc_dim = ToU32(t.alloc_dim, "alloc_dim");

  keep->offloads.resize(e);
  keep->violations.resize(e);
  keep->f_total.resize(e);
  keep->t_total.resize(e);
  keep->e_move.resize(e);
  keep->e_comp.resize(e);
  for (size_t r = 0; r < e; ++r) {
    const float* f = &t.episode[r * rl::kNumEpisodeFields];
    // Counts travel as floats in rl (exact up to 2^24, far beyond an episode's offloads).
    keep->offloads[r] = static_cast<uint32_t>(std::lround(f[rl::kOffloads]));
    keep->violations[r] = static_cast<uint32_t>(std::lround(f[rl::kViolations]));
    keep->f_total[r] = f[rl::kFairnessTotal];
    keep->t_total[r] = f[rl::kDelayTotal];
    keep->e_move[r] = f[rl::kEnergyMove];
    keep->e_comp[r] = f[rl::kEnergyComp];
  }

  BindSequence(&out->obs, t.obs, uavmec_kMaxObsFloats, "obs");
  BindSequence(&out->a1, t.a1, uavmec_kMaxFlightFloats, "a1");
  BindSequence(&out->a2, t.a2, uavmec_kMaxAllocFloats, "a2");
  BindSequence(&out->logp_flight, t.logp_flight, uavmec_kMaxSteps, "logp_flight");
  BindSequence(&out->logp_alloc, t.logp_alloc, uavmec_kMaxSteps, "logp_alloc");
  BindSequence(&out->reward, t.reward, uavmec_kMaxSteps, "reward");
  BindSequence(&out->reward_terms, t.terms, uavmec_kMaxRewardTermFloats, "reward_terms");
  BindSequence(&out->done, t.done, uavmec_kMaxSteps, "done");
  BindSequence(&out->offloads, keep->offloads, uavmec_kMaxReplicas, "offloads");
  BindSequence(&out->violations, keep->violations, uavmec_kMaxReplicas, "violations");
  BindSequence(&out->f_total, keep->f_total, uavmec_kMaxReplicas, "f_total");
  BindSequence(&out->t_total, keep->t_total, uavmec_kMaxReplicas, "t_total");
  BindSequence(&out->e_move, keep->e_move, uavmec_kMaxReplicas, "e_move");
  BindSequence(&out->e_comp, keep->e_comp, uavmec_kMaxReplicas, "e_comp");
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
  t.steps = slots;
  t.obs_dim = static_cast<int>(s.obs_dim);
  t.flight_dim = static_cast<int>(s.flight_dim);
  t.alloc_dim = static_cast<int>(s.alloc_dim);
  t.first_episode = s.episode;
  t.policy_version = s.policy_version;
  t.fragment_seq = s.fragment_seq;
  CopyOut(s.obs, &t.obs);
  CopyOut(s.a1, &t.a1);
  CopyOut(s.a2, &t.a2);
  CopyOut(s.logp_flight, &t.logp_flight);
  CopyOut(s.logp_alloc, &t.logp_alloc);
  CopyOut(s.reward, &t.reward);
  CopyOut(s.reward_terms, &t.terms);
  CopyOut(s.done, &t.done);

  const size_t e = s.replicas;
  const auto offloads = View(s.offloads), violations = View(s.violations);
  const auto f_total = View(s.f_total), t_total = View(s.t_total);
  const auto e_move = View(s.e_move), e_comp = View(s.e_comp);
  if (offloads.size != e || violations.size != e || f_total.size != e || t_total.size != e ||
      e_move.size != e || e_comp.size != e || t.reward.size() != s.steps) {
    throw std::invalid_argument("Trajectory: per-episode or reward lengths disagree with replicas");
  }
  t.episode.assign(e * rl::kNumEpisodeFields, 0.0f);
  for (size_t r = 0; r < e; ++r) {
    float* f = &t.episode[r * rl::kNumEpisodeFields];
    f[rl::kOffloads] = static_cast<float>(offloads[r]);
    f[rl::kViolations] = static_cast<float>(violations[r]);
    f[rl::kFairnessTotal] = static_cast<float>(f_total[r]);
    f[rl::kDelayTotal] = static_cast<float>(t_total[r]);
    f[rl::kEnergyMove] = static_cast<float>(e_move[r]);
    f[rl::kEnergyComp] = static_cast<float>(e_comp[r]);
    double sum = 0;
    for (int slot = 0; slot < slots; ++slot) sum += t.reward[slot * e + r];
    f[rl::kExtrinsicReturn] = static_cast<float>(sum);
  }
  return t;
}

void BindWeights(const rl::ActorWeights& w, WeightsScratch* keep, uavmec_PolicyWeights* out) {
  *out = uavmec_PolicyWeights{};
  out->uav = ToU32(w.uav, "uav");
  out->version = ToU32(w.version, "version");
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
  ExpectSize(e.a1, n * e.flight_dim, "a1");
  ExpectSize(e.a2, n * e.alloc_dim, "a2");
  *out = uavmec_ExpertSamples{};
  out->uav = ToU32(e.uav, "uav");
  out->seq = seq;
  out->count = static_cast<uint32_t>(n);
  out->obs_dim = ToU32(e.obs_dim, "obs_dim");
  out->flight_dim = ToU32(e.flight_dim, "flight_dim");
  out->alloc_dim = ToU32(e.alloc_dim, "alloc_dim");
  BindSequence(&out->obs, e.obs, uavmec_kMaxObsFloats, "obs");
  BindSequence(&out->a1, e.a1, uavmec_kMaxFlightFloats, "a1");
  BindSequence(&out->a2, e.a2, uavmec_kMaxAllocFloats, "a2");
}

rl::ExpertSamples ToExpertSamples(const uavmec_ExpertSamples& s) {
  rl::ExpertSamples e;
  e.uav = static_cast<int>(s.uav);
  e.count = static_cast<int>(s.count);
  e.obs_dim = static_cast<int>(s.obs_dim);
  e.flight_dim = static_cast<int>(s.flight_dim);
  e.alloc_dim = static_cast<int>(s.alloc_dim);
  CopyOut(s.obs, &e.obs);
  CopyOut(s.a1, &e.a1);
  CopyOut(s.a2, &e.a2);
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

}  // namespace uavmec::transport
