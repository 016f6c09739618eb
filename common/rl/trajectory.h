// The plain C++ data the learner core consumes. They mirror the DDS types of idl/uavmec.idl, so the
// learner process only copies a received sample into them; the core never knows how they
// travelled.
//
// Vocabulary: a *slot* is one time step of one episode; a Trajectory holds `replicas` episodes of
// `slots` slots each, stepped together, so its arrays have replicas x slots columns, one per
// *agent step* (the wire's `steps` field counts those columns).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace uavmec::rl {

// Per-episode objective figures of one UAV, as a Trajectory carries them (one row per replica).
enum EpisodeField {
  kOffloads = 0,
  kViolations,
  kFairnessTotal,
  kDelayTotal,
  kEnergyMove,
  kEnergyComp,
  kExtrinsicReturn,
  kNumEpisodeFields
};

inline constexpr int kNumRawRewardTerms = 6;  // docs/model.md section 6, before their weights
inline constexpr int kFlightDim = 2;

// The episode ids a batch plays, the same in-process and over DDS so that a sync run gives the same
// result either way: group g's k-th batch of batch index b plays episodes
// ((b * groups + g) * 64 + k) * replicas + r, r < replicas. In sync mode k = 0 and batch b is
// played with weights version max(0, b - run.sync_lag); in async mode b is the weights version and
// k counts the batches played with it.
inline constexpr int kMaxBatchesPerVersion = 64;
inline std::int64_t BatchFirstEpisode(std::int64_t batch, int groups, int group, int k,
                                      int replicas) {
  return ((batch * groups + group) * kMaxBatchesPerVersion + k % kMaxBatchesPerVersion) *
         static_cast<std::int64_t>(replicas);
}
// The batch index b of a batch's first episode (the inverse of BatchFirstEpisode).
inline std::int64_t BatchIndex(std::int64_t first_episode, int groups, int replicas) {
  return first_episode / (static_cast<std::int64_t>(replicas) * kMaxBatchesPerVersion * groups);
}

// How many values one agent step holds in a per-step array.
enum class StepWidth { kObs, kFlight, kAlloc, kOne, kRewardTerms };
// What the validator requires of a per-step array's values.
enum class StepRule { kFinite, kSimplex, kFlag };

// The trajectory schema: every per-agent-step array, once. Each row is
//   X(name in code, name on the wire (idl/uavmec.idl), element type, width, rule)
// and expands into the struct's members, their sizing, the recorder's slot views, the conversion
// to and from the IDL type, the validator and the learner's dimension check. Adding a field is a
// row here and a member in the IDL (docs/architecture.md, "Adding a trajectory field").
#define UAVMEC_TRAJECTORY_STEP_FIELDS(X)                                                           \
  X(obs, obs, float, ::uavmec::rl::StepWidth::kObs, ::uavmec::rl::StepRule::kFinite)               \
  /* the raw (unclipped) Gaussian sample */                                                        \
  X(flight, a1, float, ::uavmec::rl::StepWidth::kFlight, ::uavmec::rl::StepRule::kFinite)          \
  X(alloc, a2, float, ::uavmec::rl::StepWidth::kAlloc, ::uavmec::rl::StepRule::kSimplex)           \
  /* behaviour log-probs of flight and alloc */                                                    \
  X(logp_flight, logp_flight, float, ::uavmec::rl::StepWidth::kOne,                                \
    ::uavmec::rl::StepRule::kFinite)                                                               \
  X(logp_alloc, logp_alloc, float, ::uavmec::rl::StepWidth::kOne, ::uavmec::rl::StepRule::kFinite) \
  /* the extrinsic reward r_E */                                                                   \
  X(reward, reward, float, ::uavmec::rl::StepWidth::kOne, ::uavmec::rl::StepRule::kFinite)         \
  /* the six normalised reward terms before their weights */                                       \
  X(terms, reward_terms, float, ::uavmec::rl::StepWidth::kRewardTerms,                             \
    ::uavmec::rl::StepRule::kFinite)                                                               \
  /* 1 on each episode's last slot */                                                              \
  X(done, done, std::uint8_t, ::uavmec::rl::StepWidth::kOne, ::uavmec::rl::StepRule::kFlag)

// The per-episode figures that travel on the wire, one value per replica:
//   X(EpisodeField index, name on the wire)
// (kExtrinsicReturn does not travel: the receiver sums the replica's rewards).
#define UAVMEC_TRAJECTORY_EPISODE_FIELDS(X) \
  X(::uavmec::rl::kOffloads, offloads)      \
  X(::uavmec::rl::kViolations, violations)  \
  X(::uavmec::rl::kFairnessTotal, f_total)  \
  X(::uavmec::rl::kDelayTotal, t_total)     \
  X(::uavmec::rl::kEnergyMove, e_move)      \
  X(::uavmec::rl::kEnergyComp, e_comp)

// The widths of one UAV's per-step arrays.
struct StepDims {
  int obs_dim = 0;
  int flight_dim = kFlightDim;
  int alloc_dim = 0;

  constexpr int Width(StepWidth w) const {
    switch (w) {
      case StepWidth::kObs:
        return obs_dim;
      case StepWidth::kFlight:
        return flight_dim;
      case StepWidth::kAlloc:
        return alloc_dim;
      case StepWidth::kOne:
        return 1;
      case StepWidth::kRewardTerms:
        return kNumRawRewardTerms;
    }
    return 0;
  }
};

// One episode batch of one UAV: `replicas` complete episodes of `slots` slots each, stepped
// together. Column c = t * replicas + r holds slot t of replica r (replica r plays episode
// first_episode + r). Every per-step array is column-major with StepDims::Width values a column.
struct Trajectory : StepDims {
  int group = 0;
  int uav = 0;
  int replicas = 0;
  int slots = 0;
  std::int64_t first_episode = 0;
  std::int64_t policy_version = 0;  // the behaviour policy's version
  std::uint64_t fragment_seq = 0;   // per (group, uav) sender, +1 per message; gaps are counted
  // Slots at which a peer's position was a fallback (its state did not arrive in time): a batch
  // with any is not what the same seed plays in one process.
  int fallback_slots = 0;
#define UAVMEC_DECLARE_STEP_FIELD(name, wire, type, width, rule) std::vector<type> name;
  UAVMEC_TRAJECTORY_STEP_FIELDS(UAVMEC_DECLARE_STEP_FIELD)
#undef UAVMEC_DECLARE_STEP_FIELD
  std::vector<float> episode;  // kNumEpisodeFields x replicas

  // Columns of every per-step array: replicas x slots.
  int agent_steps() const { return replicas * slots; }
  // Sizes every array for the dimensions set above.
  void Resize();
  // The first array (by its code name) whose size disagrees with the dimensions, or "" when all
  // agree.
  std::string MisSizedField() const;
};

// Expert (o, flight, alloc) pairs of one UAV, from the heuristic Expert (docs/model.md section 10).
struct ExpertSamples : StepDims {
  int uav = 0;
  int count = 0;
  std::vector<float> obs;     // obs_dim x count
  std::vector<float> flight;  // flight_dim x count
  std::vector<float> alloc;   // alloc_dim x count
};

// What a UAV's actor is (docs/model.md section 7 and 9): the PPO family's stochastic policies
// (a Gaussian over the flight action, a Dirichlet over the allocation) or DDPG's deterministic
// ones (tanh flight, softmax allocation). The values travel in RunInfo and PolicyWeights.
enum class ActorKind { kStochastic = 0, kDeterministic = 1 };

// Flat actor weights of one UAV at one version: what PolicyWeights carries.
struct ActorWeights {
  ActorKind kind = ActorKind::kStochastic;
  int uav = 0;
  std::int64_t version = 0;
  std::vector<int> flight_sizes, alloc_sizes;  // layer sizes, input first
  std::vector<float> flight;  // Mlp params, then (stochastic only) the log-std (flight_dim)
  std::vector<float> alloc;   // Mlp params
  std::vector<float> obs_mean, obs_var;  // observation normaliser
};

}  // namespace uavmec::rl
