#include "rl/learner_core.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "config/config.h"

namespace uavmec::rl {
namespace {

void SaveStats(const nn::RunningMeanStd& s, checkpoint::RunningStats* out) {
  out->set_count(s.count());
  for (int d = 0; d < s.dim(); ++d) {
    out->add_mean(s.mean()[d]);
    out->add_m2(s.m2()[d]);
  }
}

void LoadStats(const checkpoint::RunningStats& in, nn::RunningMeanStd* s, const std::string& what) {
  if (in.mean_size() != s->dim() || in.m2_size() != s->dim()) {
    throw std::invalid_argument("checkpoint: " + what + " has " + std::to_string(in.mean_size()) +
                                " dimensions, expected " + std::to_string(s->dim()));
  }
  s->SetState(in.count(), {in.mean().data(), static_cast<std::size_t>(in.mean_size())},
              {in.m2().data(), static_cast<std::size_t>(in.m2_size())});
}

void SaveAdam(const nn::Adam<float>& adam, checkpoint::AdamState* out) {
  out->set_step(adam.step_count());
  const auto m = adam.first_moment(), v = adam.second_moment();
  out->mutable_m()->Add(m.begin(), m.end());
  out->mutable_v()->Add(v.begin(), v.end());
}

void LoadAdam(const checkpoint::AdamState& in, nn::Adam<float>* adam, const std::string& what) {
  if (static_cast<std::size_t>(in.m_size()) != adam->num_params() ||
      static_cast<std::size_t>(in.v_size()) != adam->num_params()) {
    throw std::invalid_argument("checkpoint: " + what + " optimiser state has " +
                                std::to_string(in.m_size()) + " values, expected " +
                                std::to_string(adam->num_params()));
  }
  std::copy(in.m().begin(), in.m().end(), adam->first_moment().begin());
  std::copy(in.v().begin(), in.v().end(), adam->second_moment().begin());
  adam->set_step_count(in.step());
}

void SaveRng(const Rng& rng, google::protobuf::RepeatedField<std::uint64_t>* out) {
  for (auto w : rng.state()) out->Add(w);
}

void LoadRng(const google::protobuf::RepeatedField<std::uint64_t>& in, Rng* rng,
             const std::string& what) {
  Rng::State s;
  if (in.size() != static_cast<int>(s.size())) {
    throw std::invalid_argument("checkpoint: " + what + " RNG state has " +
                                std::to_string(in.size()) + " words, expected 4");
  }
  std::copy(in.begin(), in.end(), s.begin());
  rng->set_state(s);
}

}  // namespace

Algo ParseAlgo(const std::string& name) {
  if (name == "ppo") return Algo::kPpo;
  if (name == "dppoil") return Algo::kDppoil;
  throw std::invalid_argument("unknown algorithm '" + name + "' (expected dppoil or ppo)");
}

const char* AlgoName(Algo algo) { return algo == Algo::kPpo ? "ppo" : "dppoil"; }

LearnerCore::LearnerCore(const config::RunConfig& config, Algo algo, int num_threads)
    : config_(config), algo_(algo), num_threads_(std::max(1, num_threads)) {
  const sim::SimParams p = config::ToSimParams(config);
  num_uavs_ = p.num_uavs;
  obs_dim_ = p.ObsDim();
  alloc_dim_ = p.AllocDim();
  steps_ = p.slots;
  replicas_ = config.run().replicas();
  groups_ = config.run().groups();
  share_ = config.network().share_parameters();
  rng_.Seed(HashSeed({config.run().seed(), 0x1ea4e5u}));
  const int num_agents = share_ ? 1 : num_uavs_;
  const int episodes_per_update = groups_ * replicas_ * (share_ ? num_uavs_ : 1);
  const bool disc = algo == Algo::kDppoil;
  for (int a = 0; a < num_agents; ++a) {
    agents_.push_back(std::make_unique<Agent>(
        config, obs_dim_, alloc_dim_, episodes_per_update, disc,
        HashSeed({config.run().seed(), 0xa9e47u, static_cast<std::uint64_t>(a)})));
    const int capacity = config.gail().expert_buffer_episodes() * steps_ * (share_ ? num_uavs_ : 1);
    expert_.push_back(std::make_unique<ExpertBuffer>(obs_dim_, alloc_dim_, capacity));
  }
  pending_.resize(num_agents);
  last_episode_means_.assign(kNumEpisodeFields, 0.0);
}

LearnerCore::~LearnerCore() = default;

std::string LearnerCore::AddTrajectory(Trajectory t) {
  std::string cause;
  const std::size_t n = static_cast<std::size_t>(t.replicas) * t.steps;
  if (t.uav < 0 || t.uav >= num_uavs_) {
    cause = "uav";
  } else if (t.group < 0 || t.group >= groups_) {
    cause = "group";
  } else if (t.obs_dim != obs_dim_ || t.alloc_dim != alloc_dim_ || t.flight_dim != kFlightDim ||
             t.steps != steps_ || t.replicas != replicas_ || t.obs.size() != n * obs_dim_ ||
             t.a1.size() != n * kFlightDim || t.a2.size() != n * alloc_dim_ ||
             t.logp_flight.size() != n || t.logp_alloc.size() != n || t.reward.size() != n ||
             t.episode.size() != static_cast<std::size_t>(kNumEpisodeFields) * t.replicas) {
    cause = "dims";
  } else {
    const std::int64_t current = agents_[AgentOf(t.uav)]->version();
    if (t.policy_version > current) {
      cause = "future";
    } else if (current - t.policy_version > config_.ppo().max_policy_lag()) {
      cause = "stale";
    } else if (config_.run().sync()) {
      // Sync mode consumes batch `current` next: an earlier batch was consumed already (a
      // replay after a restart), one past the lag cannot have been played yet.
      const std::int64_t batch = BatchIndex(t.first_episode, groups_, replicas_);
      if (batch < current) {
        cause = "stale";
      } else if (batch > current + config_.run().sync_lag()) {
        cause = "future";
      } else {
        for (const Trajectory& p : pending_[AgentOf(t.uav)]) {
          if (p.uav == t.uav && p.group == t.group && p.first_episode == t.first_episode) {
            cause = "duplicate";  // a restarted worker replaying a batch already received
            break;
          }
        }
      }
    }
  }
  if (!cause.empty()) {
    ++drops_[cause];
    return cause;
  }
  pending_[AgentOf(t.uav)].push_back(std::move(t));
  return "";
}

std::string LearnerCore::AddExpertSamples(const ExpertSamples& s) {
  const std::size_t n = static_cast<std::size_t>(std::max(s.count, 0));
  if (s.uav < 0 || s.uav >= num_uavs_) {
    ++drops_["expert_uav"];
    return "expert_uav";
  }
  if (s.obs_dim != obs_dim_ || s.alloc_dim != alloc_dim_ || s.flight_dim != kFlightDim ||
      s.obs.size() != n * obs_dim_ || s.a1.size() != n * kFlightDim ||
      s.a2.size() != n * alloc_dim_) {
    ++drops_["expert_dims"];
    return "expert_dims";
  }
  expert_[AgentOf(s.uav)]->Add(s);
  return "";
}

bool LearnerCore::ExpertBufferFull() const {
  return std::all_of(expert_.begin(), expert_.end(), [](const auto& b) { return b->full(); });
}

double LearnerCore::CurrentAlpha() const {
  if (algo_ != Algo::kDppoil) return 0.0;
  const config::Gail& g = config_.gail();
  if (g.alpha_schedule() == config::ALPHA_CONSTANT) return g.alpha();
  const double horizon = g.alpha_decay_fraction() * static_cast<double>(config_.run().episodes());
  if (horizon <= 0) return 0.0;
  return g.alpha() * std::max(0.0, 1.0 - static_cast<double>(episodes_) / horizon);
}

std::vector<UpdateStats> LearnerCore::UpdateReady() {
  const int per_agent = groups_ * (share_ ? num_uavs_ : 1);  // trajectories of replicas_ episodes
  // Async workers can outpace the learner: data that aged past max_policy_lag while it waited
  // is dropped (and counted) here too, not only on arrival.
  for (std::size_t a = 0; a < agents_.size(); ++a) {
    auto& p = pending_[a];
    const std::int64_t current = agents_[a]->version();
    const auto stale = std::remove_if(p.begin(), p.end(), [&](const Trajectory& t) {
      return current - t.policy_version > config_.ppo().max_policy_lag();
    });
    if (stale != p.end()) drops_["stale"] += p.end() - stale;
    p.erase(stale, p.end());
  }
  const bool sync = config_.run().sync();
  // An agent's next batch goes to the front of its pending list, in a fixed order, so the update
  // is the same whatever the arrival order. Sync: the batch whose index is the agent's version
  // (with sync_lag > 0 the next batch may already be pending behind it). Async: the oldest data.
  std::vector<int> ready;
  for (int a = 0; a < static_cast<int>(agents_.size()); ++a) {
    auto& p = pending_[a];
    const std::int64_t current = agents_[a]->version();
    auto key = [&](const Trajectory& t) {
      const std::int64_t batch = BatchIndex(t.first_episode, groups_, replicas_);
      return std::make_tuple(sync ? batch != current : false, t.policy_version, t.group, t.uav,
                             t.first_episode);
    };
    std::stable_sort(p.begin(), p.end(),
                     [&](const Trajectory& x, const Trajectory& y) { return key(x) < key(y); });
    const auto in_batch =
        sync ? std::count_if(p.begin(), p.end(),
                             [&](const Trajectory& t) {
                               return BatchIndex(t.first_episode, groups_, replicas_) == current;
                             })
             : static_cast<std::ptrdiff_t>(p.size());
    if (in_batch >= per_agent) ready.push_back(a);
  }
  if (ready.empty()) return {};
  if (sync && ready.size() < agents_.size()) return {};  // the barrier
  const double alpha = CurrentAlpha();
  if (config_.network().anneal_learning_rate()) {
    const double left = 1.0 - static_cast<double>(episodes_) / config_.run().episodes();
    for (int a : ready)
      agents_[a]->SetLearningRate(config_.network().learning_rate() * std::max(left, 0.0));
  }
  std::vector<std::vector<const Trajectory*>> batches(ready.size());
  std::vector<double> sums(kNumEpisodeFields, 0.0);
  std::int64_t consumed_episodes = 0;
  for (std::size_t i = 0; i < ready.size(); ++i) {
    for (int k = 0; k < per_agent; ++k) {
      const Trajectory& t = pending_[ready[i]][k];
      batches[i].push_back(&t);
      for (int r = 0; r < t.replicas; ++r) {
        for (int f = 0; f < kNumEpisodeFields; ++f) sums[f] += t.episode[r * kNumEpisodeFields + f];
      }
      consumed_episodes += t.replicas;
      env_steps_ += t.num_steps();
    }
  }
  std::vector<UpdateStats> stats(ready.size());
  const bool use_expert = algo_ == Algo::kDppoil;
  // Agents are handed out one at a time rather than dealt in advance: a thread that shares its
  // core with something else (a pipelined rollout, a worker process) then does fewer of them.
  // Each agent's update is deterministic on its own, so the result does not depend on who ran it.
  std::atomic<std::size_t> next{0};
  auto run = [&] {
    for (std::size_t i = next++; i < ready.size(); i = next++) {
      const int a = ready[i];
      stats[i] = agents_[a]->Update(batches[i], use_expert ? expert_[a].get() : nullptr, alpha);
    }
  };
  const int threads = std::min<int>(num_threads_, static_cast<int>(ready.size()));
  std::vector<std::thread> pool;
  for (int w = 1; w < threads; ++w) pool.emplace_back(run);
  run();
  for (auto& th : pool) th.join();
  for (int a : ready) pending_[a].erase(pending_[a].begin(), pending_[a].begin() + per_agent);
  // A world episode is N UAV-episodes.
  const double world_episodes = static_cast<double>(consumed_episodes) / num_uavs_;
  for (int f = 0; f < kNumEpisodeFields; ++f) last_episode_means_[f] = sums[f] / world_episodes;
  uav_episodes_ += consumed_episodes;
  episodes_ = uav_episodes_ / num_uavs_;
  ++updates_;
  return stats;
}

ActorWeights LearnerCore::Weights(int uav) const {
  const Agent& a = *agents_.at(AgentOf(uav));
  return a.actor().ExportWeights(uav, a.version());
}

std::int64_t LearnerCore::version(int uav) const { return agents_.at(AgentOf(uav))->version(); }

std::int64_t LearnerCore::min_version() const {
  std::int64_t v = agents_.front()->version();
  for (const auto& a : agents_) v = std::min(v, a->version());
  return v;
}

checkpoint::Checkpoint LearnerCore::ToCheckpoint() const {
  checkpoint::Checkpoint c;
  *c.mutable_config() = config_;
  c.set_algo(AlgoName(algo_));
  c.set_version(min_version());
  c.set_created_by("uavmec learner");
  SaveRng(rng_, c.mutable_rng_state());
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    Agent& agent = *agents_[i];
    checkpoint::Agent* out = c.add_agents();
    out->set_uav(share_ ? -1 : static_cast<int>(i));
    out->set_version(agent.version());
    for (const auto& ref : agent.Networks()) {
      checkpoint::Network* n = out->add_networks();
      n->set_name(ref.name);
      for (int s : ref.mlp->sizes()) n->add_layer_sizes(s);
      const auto p = ref.mlp->params();
      n->mutable_params()->Add(p.begin(), p.end());
      if (std::string(ref.name) == "flight") {
        const auto& ls = agent.actor().log_std();
        n->mutable_params()->Add(ls.data(), ls.data() + ls.size());
      }
      SaveAdam(*ref.adam, n->mutable_adam());
    }
    SaveAdam(agent.log_std_adam(), out->mutable_log_std_adam());
    SaveStats(agent.actor().obs_norm(), out->mutable_obs_stats());
    SaveStats(agent.return_scaler().return_stats(), out->mutable_return_stats());
    const auto ret = agent.return_scaler().returns();
    out->mutable_return_accumulators()->Add(ret.begin(), ret.end());
    SaveRng(agent.rng(), out->mutable_rng_state());
  }
  checkpoint::Counters* k = c.mutable_counters();
  k->set_episodes(episodes_);
  k->set_env_steps(env_steps_);
  k->set_updates(updates_);
  for (const auto& [cause, n] : drops_) (*k->mutable_drops())[cause] = n;
  return c;
}

void LearnerCore::Restore(const checkpoint::Checkpoint& c) {
  if (c.algo() != AlgoName(algo_)) {
    throw std::invalid_argument("checkpoint: algorithm is '" + c.algo() + "', this run is '" +
                                AlgoName(algo_) + "'");
  }
  if (c.agents_size() != static_cast<int>(agents_.size())) {
    throw std::invalid_argument("checkpoint: holds " + std::to_string(c.agents_size()) +
                                " agents, this config has " + std::to_string(agents_.size()));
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
  for (int i = 0; i < c.agents_size(); ++i) {
    const checkpoint::Agent& in = c.agents(i);
    Agent& agent = *agents_[i];
    const std::string who = "agent " + std::to_string(i);
    auto refs = agent.Networks();
    if (in.networks_size() != static_cast<int>(refs.size())) {
      throw std::invalid_argument("checkpoint: " + who + " has " +
                                  std::to_string(in.networks_size()) + " networks, expected " +
                                  std::to_string(refs.size()));
    }
    for (std::size_t k = 0; k < refs.size(); ++k) {
      const checkpoint::Network& n = in.networks(static_cast<int>(k));
      const auto& ref = refs[k];
      const std::string what = who + " " + ref.name;
      if (n.name() != ref.name) {
        throw std::invalid_argument("checkpoint: " + who + " network " + std::to_string(k) +
                                    " is '" + n.name() + "', expected '" + ref.name + "'");
      }
      const std::vector<int> sizes(n.layer_sizes().begin(), n.layer_sizes().end());
      if (sizes != ref.mlp->sizes()) {
        throw std::invalid_argument("checkpoint: " + what +
                                    " layer sizes differ from the config's");
      }
      const bool flight = std::string(ref.name) == "flight";
      const std::size_t expect = ref.mlp->num_params() + (flight ? kFlightDim : 0);
      if (static_cast<std::size_t>(n.params_size()) != expect) {
        throw std::invalid_argument("checkpoint: " + what + " has " +
                                    std::to_string(n.params_size()) + " parameters, expected " +
                                    std::to_string(expect));
      }
      std::copy(n.params().begin(), n.params().begin() + ref.mlp->num_params(),
                ref.mlp->params().begin());
      if (flight) {
        std::copy(n.params().begin() + ref.mlp->num_params(), n.params().end(),
                  agent.actor().log_std().data());
      }
      LoadAdam(n.adam(), ref.adam, what);
    }
    LoadAdam(in.log_std_adam(), &agent.log_std_adam(), who + " log-std");
    LoadStats(in.obs_stats(), &agent.actor().obs_norm(), who + " observation normaliser");
    LoadStats(in.return_stats(), &agent.return_scaler().mutable_return_stats(),
              who + " return scaler");
    auto ret = agent.return_scaler().returns();
    if (static_cast<std::size_t>(in.return_accumulators_size()) != ret.size()) {
      throw std::invalid_argument("checkpoint: " + who + " return accumulators differ in count");
    }
    std::copy(in.return_accumulators().begin(), in.return_accumulators().end(), ret.begin());
    LoadRng(in.rng_state(), &agent.rng(), who);
    agent.set_version(in.version());
  }
  LoadRng(c.rng_state(), &rng_, "learner");
  episodes_ = c.counters().episodes();
  uav_episodes_ = episodes_ * num_uavs_;
  env_steps_ = c.counters().env_steps();
  updates_ = c.counters().updates();
  drops_.clear();
  for (const auto& [cause, n] : c.counters().drops()) drops_[cause] = n;
  for (auto& p : pending_) p.clear();
}

}  // namespace uavmec::rl
