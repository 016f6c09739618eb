#include "rl/rollout.h"

#include <algorithm>

#include "sim/heuristic_policies.h"

namespace uavmec::rl {

namespace {

// The columns of `slot` in a per-step array of `width` values a column (replicas columns a slot).
template <typename T>
T* SlotColumns(std::vector<T>& field, const Trajectory& t, StepWidth width, int slot) {
  return &field[static_cast<std::size_t>(slot) * t.replicas * t.Width(width)];
}

template <typename T>
void RecordSlot(std::vector<T>& field, const Trajectory& t, StepWidth width, int slot,
                const T* values) {
  std::copy(values, values + t.replicas * t.Width(width), SlotColumns(field, t, width, slot));
}

}  // namespace

TrajectoryRecorder::TrajectoryRecorder(int uav, int replicas, int slots, int obs_dim,
                                       int alloc_dim) {
  t_.uav = uav;
  t_.replicas = replicas;
  t_.slots = slots;
  t_.obs_dim = obs_dim;
  t_.alloc_dim = alloc_dim;
  t_.Resize();
}

void TrajectoryRecorder::Begin(int group, std::int64_t first_episode, std::int64_t policy_version,
                               std::uint64_t fragment_seq) {
  t_.group = group;
  t_.first_episode = first_episode;
  t_.policy_version = policy_version;
  t_.fragment_seq = fragment_seq;
  t_.fallback_slots = 0;
  t_.Resize();  // a moved-from trajectory gets its storage back
}

void TrajectoryRecorder::RecordActions(int slot, const float* obs, const float* flight,
                                       const float* alloc) {
  RecordSlot(t_.obs, t_, StepWidth::kObs, slot, obs);
  RecordSlot(t_.flight, t_, StepWidth::kFlight, slot, flight);
  RecordSlot(t_.alloc, t_, StepWidth::kAlloc, slot, alloc);
}

void TrajectoryRecorder::RecordOutcome(int slot, const float* reward, const float* terms) {
  RecordSlot(t_.reward, t_, StepWidth::kOne, slot, reward);
  RecordSlot(t_.terms, t_, StepWidth::kRewardTerms, slot, terms);
  std::uint8_t* done = SlotColumns(t_.done, t_, StepWidth::kOne, slot);
  std::fill(done, done + t_.replicas, slot == t_.slots - 1 ? 1 : 0);
}

void CopyEpisodeStats(const sim::EpisodeStats& s, float* out) {
  out[kOffloads] = static_cast<float>(s.offloads);
  out[kViolations] = static_cast<float>(s.violations);
  out[kFairnessTotal] = static_cast<float>(s.fairness_total);
  out[kDelayTotal] = static_cast<float>(s.delay_total);
  out[kEnergyMove] = static_cast<float>(s.e_move);
  out[kEnergyComp] = static_cast<float>(s.e_comp);
  out[kExtrinsicReturn] = static_cast<float>(s.extrinsic_return);
}

void TrajectoryRecorder::Finish(const sim::SubAreaBatch& sub) {
  for (int r = 0; r < t_.replicas; ++r)
    CopyEpisodeStats(sub.stats(r), &t_.episode[r * kNumEpisodeFields]);
}

void LearnedPolicy::Act(sim::SubAreaBatch& sub, const float* obs, float* flight, float* alloc) {
  actor_->Act(obs, sub.replicas(), nullptr, flight, alloc, nullptr, nullptr);
}

std::vector<ExpertSamples> CollectExpertSamples(const sim::SimParams& params,
                                                const sim::Layout& layout, int replicas,
                                                std::uint64_t seed, std::int64_t first_episode,
                                                std::int64_t episodes) {
  sim::World world(params, layout, replicas);
  std::vector<sim::ExpertPolicy> experts;
  for (int u = 0; u < params.num_uavs; ++u) experts.emplace_back(params, world.sub(u));
  std::vector<ExpertSamples> out(params.num_uavs);
  for (int u = 0; u < params.num_uavs; ++u) {
    out[u].uav = u;
    out[u].obs_dim = params.ObsDim();
    out[u].alloc_dim = params.AllocDim();
  }
  for (std::int64_t first = first_episode; first < first_episode + episodes; first += replicas) {
    const int live =
        static_cast<int>(std::min<std::int64_t>(replicas, first_episode + episodes - first));
    world.Reset(seed, first);
    sim::PlayEpisodes(
        world,
        [&](int u, int) {
          experts[u].Act(world.sub(u), world.obs(u), world.a1(u), world.a2(u));
          ExpertSamples& s = out[u];
          s.obs.insert(s.obs.end(), world.obs(u), world.obs(u) + live * params.ObsDim());
          s.flight.insert(s.flight.end(), world.a1(u), world.a1(u) + live * kFlightDim);
          s.alloc.insert(s.alloc.end(), world.a2(u), world.a2(u) + live * params.AllocDim());
          s.count += live;
        },
        [](int, int) {});
  }
  return out;
}

}  // namespace uavmec::rl
