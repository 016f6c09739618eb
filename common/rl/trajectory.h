// The plain C++ data the learner core consumes. They mirror the DDS types of idl/uavmec.idl field
// for field, so the learner process only copies a received sample into them; the core never knows
// how they travelled.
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

inline constexpr int kNumRawRewardTerms = 6;  // MODEL.md section 6, before their weights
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

// One episode batch of one UAV: `replicas` complete episodes of `steps` slots each, stepped
// together. Column c = t * replicas + r holds slot t of replica r (replica r plays episode
// first_episode + r). Every array is column-major with the per-step width given by its name.
struct Trajectory {
  int group = 0;
  int uav = 0;
  int replicas = 0;
  int steps = 0;
  int obs_dim = 0;
  int flight_dim = kFlightDim;
  int alloc_dim = 0;
  std::int64_t first_episode = 0;
  std::int64_t policy_version = 0;  // the behaviour policy's version
  std::uint64_t fragment_seq = 0;   // per (group, uav) sender, +1 per message; gaps are counted
  std::vector<float> obs;           // obs_dim x N
  std::vector<float> a1;            // flight_dim x N, the raw (unclipped) Gaussian sample
  std::vector<float> a2;            // alloc_dim x N
  std::vector<float> logp_flight;   // N: behaviour log-prob of a1
  std::vector<float> logp_alloc;    // N: behaviour log-prob of a2
  std::vector<float> reward;        // N: extrinsic r_E
  std::vector<float> terms;         // kNumRawRewardTerms x N
  std::vector<std::uint8_t> done;   // N: 1 on each episode's last slot
  std::vector<float> episode;       // kNumEpisodeFields x replicas

  int num_steps() const { return replicas * steps; }
  // Sizes every array for the dimensions set above.
  void Resize();
};

// Expert (o, a1, a2) pairs of one UAV, from the heuristic Expert (MODEL.md section 10).
struct ExpertSamples {
  int uav = 0;
  int count = 0;
  int obs_dim = 0;
  int flight_dim = kFlightDim;
  int alloc_dim = 0;
  std::vector<float> obs;  // obs_dim x count
  std::vector<float> a1;   // flight_dim x count
  std::vector<float> a2;   // alloc_dim x count
};

// Flat actor weights of one UAV at one version: what PolicyWeights carries.
struct ActorWeights {
  int uav = 0;
  std::int64_t version = 0;
  std::vector<int> flight_sizes, alloc_sizes;  // layer sizes, input first
  std::vector<float> flight;                   // Mlp params, then the log-std (flight_dim)
  std::vector<float> alloc;                    // Mlp params
  std::vector<float> obs_mean, obs_var;        // observation normaliser
};

}  // namespace uavmec::rl
