// Glue between the simulator and the learner data: recording a sub-area batch's episode into a
// Trajectory as it is stepped, acting with an Actor as a sim::Policy, and collecting the Expert's
// (o, flight, alloc) pairs. Used by the in-process driver, the rollout worker and the expert
// generator.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "base/rng.h"
#include "rl/actor.h"
#include "rl/trajectory.h"
#include "sim/policy.h"
#include "sim/sub_area.h"
#include "sim/world.h"

namespace uavmec::rl {

// The behaviour policy's sampling stream of one UAV for one batch.
inline std::uint64_t SamplingSeed(std::uint64_t run_seed, std::int64_t first_episode, int uav) {
  return HashSeed({run_seed, static_cast<std::uint64_t>(first_episode),
                   static_cast<std::uint64_t>(uav), 0x5a3b1eu});
}

// Fills one Trajectory slot by slot. Record after the actor has acted (obs, actions, log-probs)
// and again after the world has stepped (reward, terms).
class TrajectoryRecorder {
 public:
  TrajectoryRecorder(int uav, int replicas, int slots, int obs_dim, int alloc_dim);

  void Begin(int group, std::int64_t first_episode, std::int64_t policy_version,
             std::uint64_t fragment_seq);
  void RecordActions(int slot, const float* obs, const float* flight, const float* alloc);
  // Where the actor writes the behaviour log-probs of `slot` (replicas floats each).
  float* logp_flight(int slot) { return &t_.logp_flight[slot * t_.replicas]; }
  float* logp_alloc(int slot) { return &t_.logp_alloc[slot * t_.replicas]; }
  void RecordOutcome(int slot, const float* reward, const float* terms);
  // Copies each replica's episode figures; the trajectory is then complete.
  void Finish(const sim::SubAreaBatch& sub);

  Trajectory& trajectory() { return t_; }

 private:
  Trajectory t_;
};

void CopyEpisodeStats(const sim::EpisodeStats& s, float* out);  // kNumEpisodeFields values

// The actor behind an element of a container of actors (by value, pointer or unique_ptr).
inline Actor& AsActor(Actor& a) { return a; }
inline Actor& AsActor(Actor* a) { return *a; }
inline Actor& AsActor(const std::unique_ptr<Actor>& a) { return *a; }

// Plays `world`'s current episodes (already Reset) with actors[i], sampling from rngs[i], and
// records them into recorders[i] (already Begun), which it Finishes: the behaviour rollout of the
// in-process driver, the rollout worker, the tests and the benchmarks. `world` is a sim::World or
// a one-UAV view as sim::PlayEpisodes takes, with obs(i), a1(i), a2(i), reward(i), terms(i),
// replicas() and sub(i); `actors` anything indexable whose elements AsActor takes.
template <typename WorldLike, typename Actors>
void PlayRecorded(WorldLike& world, Actors&& actors, Rng* rngs, TrajectoryRecorder* recorders) {
  const int replicas = world.replicas();
  sim::PlayEpisodes(
      world,
      [&](int i, int slot) {
        AsActor(actors[i]).Act(world.obs(i), replicas, &rngs[i], world.a1(i), world.a2(i),
                               recorders[i].logp_flight(slot), recorders[i].logp_alloc(slot));
        recorders[i].RecordActions(slot, world.obs(i), world.a1(i), world.a2(i));
      },
      [&](int i, int slot) { recorders[i].RecordOutcome(slot, world.reward(i), world.terms(i)); });
  for (int i = 0; i < world.num_uavs(); ++i) recorders[i].Finish(world.sub(i));
}

// An Actor acting for one UAV in evaluation: deterministic (Gaussian mean, Dirichlet mean).
class LearnedPolicy : public sim::Policy {
 public:
  explicit LearnedPolicy(std::unique_ptr<Actor> actor) : actor_(std::move(actor)) {}
  void Act(sim::SubAreaBatch& sub, const float* obs, float* flight, float* alloc) override;

 private:
  std::unique_ptr<Actor> actor_;
};

// Runs the Expert on whole in-process worlds for `episodes` episodes (seeded by seed) and returns
// its (o, flight, alloc) pairs, one ExpertSamples per UAV.
std::vector<ExpertSamples> CollectExpertSamples(const sim::SimParams& params,
                                                const sim::Layout& layout, int replicas,
                                                std::uint64_t seed, std::int64_t first_episode,
                                                std::int64_t episodes);

}  // namespace uavmec::rl
