#include "rl/learner_core.h"

#include <algorithm>
#include <atomic>
#include <limits>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "base/clock.h"
#include "config/config.h"
#include "rl/checkpoint_state.h"

namespace uavmec::rl {
namespace {
constexpr std::int64_t kMaxWorldWaitVersions = 8;
}  // namespace

config::RunConfig WithAlgorithm(config::RunConfig config, const std::string& name) {
  config.mutable_run()->set_algorithm(ParseAlgorithm(name));
  return config;
}

LearnerCore::LearnerCore(const config::RunConfig& config, int num_threads)
    : config_(config),
      layout_(AgentLayout::FromConfig(config)),
      num_threads_(std::max(1, num_threads)),
      algorithm_(MakeAlgorithm(config, layout_)) {
  rng_.Seed(HashSeed({config.run().seed(), 0x1ea4e5u}));
  pending_.resize(layout_.num_agents());
  versions_.assign(layout_.num_agents(), 0);
  last_episode_means_.assign(kNumEpisodeFields, 0.0);
}

LearnerCore::~LearnerCore() = default;

std::string LearnerCore::AddTrajectory(Trajectory t) {
  std::string cause;
  if (t.uav < 0 || t.uav >= layout_.num_uavs) {
    cause = "uav";
  } else if (t.group < 0 || t.group >= layout_.groups) {
    cause = "group";
  } else if (t.obs_dim != layout_.obs_dim || t.alloc_dim != layout_.alloc_dim ||
             t.flight_dim != kFlightDim || t.slots != layout_.slots ||
             t.replicas != layout_.replicas || !t.MisSizedField().empty()) {
    cause = "dims";
  } else {
    const int agent = layout_.AgentOf(t.uav);
    const std::int64_t current = versions_[agent];
    if (t.policy_version > current) {
      cause = "future";
    } else if (current - t.policy_version > algorithm_->max_policy_lag()) {
      cause = "stale";
    } else if (config_.run().sync()) {
      // Sync mode consumes batch `current` next: an earlier batch was consumed already (a
      // replay after a restart), one past the lag cannot have been played yet.
      const std::int64_t batch = BatchIndex(t.first_episode, layout_.groups, layout_.replicas);
      if (batch < current) {
        cause = "stale";
      } else if (batch > current + config_.run().sync_lag()) {
        cause = "future";
      }
    }
    if (cause.empty()) {
      for (const Trajectory& p : pending_[agent]) {
        if (p.uav == t.uav && p.group == t.group && p.first_episode == t.first_episode) {
          cause = "duplicate";  // a restarted worker replaying a batch already received
          break;
        }
      }
    }
  }
  if (!cause.empty()) {
    ++drops_[cause];
    return cause;
  }
  fallback_slots_ += t.fallback_slots;
  pending_[layout_.AgentOf(t.uav)].push_back(std::move(t));
  return "";
}

std::int64_t LearnerCore::NeededBatch() const { return config_.run().sync() ? min_version() : -1; }

std::vector<std::pair<int, int>> LearnerCore::MissingSenders() const {
  std::vector<std::pair<int, int>> missing;
  const std::int64_t batch = NeededBatch();
  if (batch < 0) return missing;
  for (int g = 0; g < layout_.groups; ++g) {
    for (int u = 0; u < layout_.num_uavs; ++u) {
      const auto& p = pending_[layout_.AgentOf(u)];
      const bool have = std::any_of(p.begin(), p.end(), [&](const Trajectory& t) {
        return t.group == g && t.uav == u &&
               BatchIndex(t.first_episode, layout_.groups, layout_.replicas) == batch;
      });
      if (!have) missing.emplace_back(g, u);
    }
  }
  return missing;
}

std::string LearnerCore::AddExpertSamples(const ExpertSamples& s) {
  const std::size_t n = static_cast<std::size_t>(std::max(s.count, 0));
  if (s.uav < 0 || s.uav >= layout_.num_uavs) {
    ++drops_["expert_uav"];
    return "expert_uav";
  }
  if (s.obs_dim != layout_.obs_dim || s.alloc_dim != layout_.alloc_dim ||
      s.flight_dim != kFlightDim || s.obs.size() != n * layout_.obs_dim ||
      s.flight.size() != n * kFlightDim || s.alloc.size() != n * layout_.alloc_dim) {
    ++drops_["expert_dims"];
    return "expert_dims";
  }
  if (s.count > 0 && algorithm_->AddExpertSamples(layout_.AgentOf(s.uav), s) == s.count) {
    ++drops_["expert_overflow"];
    return "expert_overflow";
  }
  return "";
}

std::vector<int> LearnerCore::SelectRound() {
  const bool sync = config_.run().sync();
  if (!sync && algorithm_->joins_worlds()) return SelectWholeWorlds();
  const int per_agent = layout_.groups * (layout_.share ? layout_.num_uavs : 1);
  // An agent's next batch goes to the front of its pending list, in a fixed order, so the update
  // is the same whatever the arrival order. Sync: the batch whose index is the agent's version
  // (with sync_lag > 0 the next batch may already be pending behind it). Async: the oldest data.
  std::vector<int> ready;
  for (int a = 0; a < layout_.num_agents(); ++a) {
    auto& p = pending_[a];
    const std::int64_t current = versions_[a];
    auto in_batch = [&](const Trajectory& t) {
      return BatchIndex(t.first_episode, layout_.groups, layout_.replicas) == current;
    };
    auto key = [&](const Trajectory& t) {
      return std::make_tuple(sync ? !in_batch(t) : false, t.policy_version, t.group, t.uav,
                             t.first_episode);
    };
    std::stable_sort(p.begin(), p.end(),
                     [&](const Trajectory& x, const Trajectory& y) { return key(x) < key(y); });
    const auto complete =
        sync ? std::count_if(p.begin(), p.end(), in_batch) : static_cast<std::ptrdiff_t>(p.size());
    if (complete >= per_agent) ready.push_back(a);
  }
  if (sync && static_cast<int>(ready.size()) < layout_.num_agents()) return {};  // the barrier
  return ready;
}

std::vector<int> LearnerCore::SelectWholeWorlds() {
  // A world is one group's episode batch: complete once every UAV's trajectory of it is pending.
  struct World {
    std::vector<bool> present;
    int count = 0;
    std::int64_t oldest = std::numeric_limits<std::int64_t>::max();
  };
  std::map<std::pair<int, std::int64_t>, World> worlds;
  for (const auto& p : pending_) {
    for (const Trajectory& t : p) {
      World& w = worlds[{t.group, t.first_episode}];
      if (w.present.empty()) w.present.assign(layout_.num_uavs, false);
      if (!w.present[t.uav]) ++w.count;
      w.present[t.uav] = true;
      w.oldest = std::min(w.oldest, t.policy_version);
    }
  }
  std::vector<std::tuple<std::int64_t, int, std::int64_t>> complete;  // oldest, group, episode
  for (const auto& [key, w] : worlds) {
    if (w.count == layout_.num_uavs) complete.emplace_back(w.oldest, key.first, key.second);
  }
  if (static_cast<int>(complete.size()) < layout_.groups) return {};
  std::sort(complete.begin(), complete.end());
  std::map<std::pair<int, std::int64_t>, int> rank;
  for (int i = 0; i < layout_.groups; ++i) {
    rank[{std::get<1>(complete[i]), std::get<2>(complete[i])}] = i;
  }
  std::vector<int> all;
  for (int a = 0; a < layout_.num_agents(); ++a) {
    auto key = [&](const Trajectory& t) {
      const auto it = rank.find({t.group, t.first_episode});
      return std::make_tuple(it == rank.end() ? layout_.groups : it->second, t.uav);
    };
    std::stable_sort(pending_[a].begin(), pending_[a].end(),
                     [&](const Trajectory& x, const Trajectory& y) { return key(x) < key(y); });
    all.push_back(a);
  }
  return all;
}

void LearnerCore::RunParallel(int count, const std::function<void(int)>& task) const {
  // Tasks are handed out one at a time rather than dealt in advance: a thread that shares its
  // core with something else (a pipelined rollout, a worker process) then does fewer of them.
  // Each task is deterministic on its own, so the result does not depend on who ran it.
  std::atomic<int> next{0};
  auto run = [&] {
    for (int i = next++; i < count; i = next++) task(i);
  };
  const int threads = std::min(num_threads_, count);
  std::vector<std::thread> pool;
  for (int w = 1; w < threads; ++w) pool.emplace_back(run);
  run();
  for (auto& th : pool) th.join();
}

std::vector<UpdateStats> LearnerCore::UpdateReady() {
  // Workers can outpace the learner: data that aged past the algorithm's policy lag while it
  // waited is dropped (and counted) here too, not only on arrival. For an algorithm that joins
  // worlds in async mode, that is a trajectory whose world never completed.
  // An off-policy algorithm takes data of any age, but a trajectory does not wait for its world
  // longer than kMaxWorldWaitVersions.
  const bool waits_for_worlds = algorithm_->joins_worlds() && !config_.run().sync();
  const char* aged_cause = waits_for_worlds ? "incomplete_world" : "stale";
  const std::int64_t max_age = waits_for_worlds
                                   ? std::min(algorithm_->max_policy_lag(), kMaxWorldWaitVersions)
                                   : algorithm_->max_policy_lag();
  for (int a = 0; a < layout_.num_agents(); ++a) {
    auto& p = pending_[a];
    const auto stale = std::remove_if(p.begin(), p.end(), [&](const Trajectory& t) {
      return versions_[a] - t.policy_version > max_age;
    });
    if (stale != p.end()) drops_[aged_cause] += p.end() - stale;
    p.erase(stale, p.end());
  }
  const std::vector<int> ready = SelectRound();
  if (ready.empty()) return {};
  const int per_agent = layout_.groups * (layout_.share ? layout_.num_uavs : 1);
  Round round;
  round.progress = {episodes_, config_.run().episodes()};
  std::vector<double> sums(kNumEpisodeFields, 0.0);
  std::int64_t consumed_episodes = 0, lag_sum = 0, lag_max = 0, consumed = 0;
  for (int a : ready) {
    Round::Batch& b = round.batches.emplace_back();
    b.agent = a;
    for (int k = 0; k < per_agent; ++k) {
      const Trajectory& t = pending_[a][k];
      b.trajectories.push_back(&t);
      const std::int64_t lag = versions_[a] - t.policy_version;
      lag_sum += lag;
      lag_max = std::max(lag_max, lag);
      ++consumed;
      for (int r = 0; r < t.replicas; ++r) {
        for (int f = 0; f < kNumEpisodeFields; ++f) sums[f] += t.episode[r * kNumEpisodeFields + f];
      }
      consumed_episodes += t.replicas;
      env_steps_ += t.agent_steps();
    }
  }
  const std::int64_t update_start = MonotonicNs();
  std::vector<UpdateStats> stats = algorithm_->Update(
      round, [this](int count, const std::function<void(int)>& task) { RunParallel(count, task); });
  last_update_s_ = SecondsSince(update_start);
  for (int a : ready) {
    pending_[a].erase(pending_[a].begin(), pending_[a].begin() + per_agent);
    ++versions_[a];
  }
  // A world episode is N UAV-episodes.
  const double world_episodes = static_cast<double>(consumed_episodes) / layout_.num_uavs;
  for (int f = 0; f < kNumEpisodeFields; ++f) last_episode_means_[f] = sums[f] / world_episodes;
  last_lag_mean_ = static_cast<double>(lag_sum) / static_cast<double>(consumed);
  last_lag_max_ = lag_max;
  uav_episodes_ += consumed_episodes;
  episodes_ = uav_episodes_ / layout_.num_uavs;
  ++updates_;
  return stats;
}

ActorWeights LearnerCore::Weights(int uav) const {
  const int agent = layout_.AgentOf(uav);
  return algorithm_->Weights(agent, uav, versions_.at(agent));
}

std::unique_ptr<Actor> LearnerCore::NewActor(int uav) const {
  auto actor =
      std::make_unique<Actor>(layout_.obs_dim, layout_.alloc_dim, config_.network().hidden(),
                              config_.network().layers(), ActorKindOf(config_.run().algorithm()));
  actor->ImportWeights(Weights(uav));
  return actor;
}

std::int64_t LearnerCore::min_version() const {
  return *std::min_element(versions_.begin(), versions_.end());
}

checkpoint::Checkpoint LearnerCore::ToCheckpoint() const {
  checkpoint::Checkpoint c;
  *c.mutable_config() = config_;
  c.set_algo(algorithm_name());
  c.set_version(min_version());
  c.set_created_by("uavmec learner");
  SaveRng(rng_, c.mutable_rng_state());
  for (int a = 0; a < layout_.num_agents(); ++a) {
    checkpoint::Agent* out = c.add_agents();
    out->set_uav(layout_.share ? -1 : a);
    out->set_version(versions_[a]);
  }
  algorithm_->Save(&c);
  checkpoint::Counters* k = c.mutable_counters();
  k->set_episodes(episodes_);
  k->set_env_steps(env_steps_);
  k->set_updates(updates_);
  for (const auto& [cause, n] : drops_) (*k->mutable_drops())[cause] = n;
  k->set_fallback_slots(fallback_slots_);
  return c;
}

void LearnerCore::Restore(const checkpoint::Checkpoint& c) {
  if (c.algo() != algorithm_name()) {
    throw std::invalid_argument("checkpoint: algorithm is '" + c.algo() + "', this run is '" +
                                algorithm_name() + "'");
  }
  if (c.agents_size() != layout_.num_agents()) {
    throw std::invalid_argument("checkpoint: holds " + std::to_string(c.agents_size()) +
                                " agents, this config has " + std::to_string(layout_.num_agents()));
  }
  // Sync mode consumes batch v at version v for every agent at once: agents at different
  // versions (an async run's checkpoint) would never pass the barrier.
  if (config_.run().sync()) {
    for (const checkpoint::Agent& a : c.agents()) {
      if (a.version() != c.agents(0).version()) {
        throw std::invalid_argument("checkpoint: its agents are at different versions (" +
                                    std::to_string(c.agents(0).version()) + " and " +
                                    std::to_string(a.version()) +
                                    "), which only an async run (run.sync false) can continue");
      }
    }
  }
  // A refused checkpoint changes nothing: the algorithms check as they copy, agent by agent, so
  // a throwaway algorithm of this config takes the checkpoint first, and this one only after it
  // succeeded (a restore briefly holds the checkpoint's state twice, replay buffers included).
  MakeAlgorithm(config_, layout_)->Restore(c);
  Rng rng = rng_;
  LoadRng(c.rng_state(), &rng, "learner");
  algorithm_->Restore(c);
  rng_ = rng;
  for (int a = 0; a < layout_.num_agents(); ++a) versions_[a] = c.agents(a).version();
  episodes_ = c.counters().episodes();
  uav_episodes_ = episodes_ * layout_.num_uavs;
  env_steps_ = c.counters().env_steps();
  updates_ = c.counters().updates();
  drops_.clear();
  for (const auto& [cause, n] : c.counters().drops()) drops_[cause] = n;
  fallback_slots_ = c.counters().fallback_slots();
  for (auto& p : pending_) p.clear();
}

}  // namespace uavmec::rl
