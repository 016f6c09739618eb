#include "rl/algorithm.h"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "config/config.h"
#include "rl/ddpg.h"
#include "rl/dppoil.h"
#include "rl/maddpg.h"
#include "rl/mappo.h"
#include "rl/ppo.h"
#include "rl/worlds.h"

namespace uavmec::rl {

void UpdateStats::Set(const std::string& name, double value) {
  for (auto& [n, v] : values_) {
    if (n == name) {
      v = value;
      return;
    }
  }
  values_.emplace_back(name, value);
}

double UpdateStats::Get(const std::string& name) const {
  for (const auto& [n, v] : values_) {
    if (n == name) return v;
  }
  throw std::out_of_range("update stats: no figure named '" + name + "'");
}

bool UpdateStats::Has(const std::string& name) const {
  return std::any_of(values_.begin(), values_.end(),
                     [&](const auto& nv) { return nv.first == name; });
}

JoinedWorlds JoinWorlds(const Round& round, int num_uavs) {
  JoinedWorlds j;
  for (const Round::Batch& b : round.batches) {
    for (const Trajectory* t : b.trajectories) {
      const auto [it, added] = j.index.emplace(std::make_pair(t->group, t->first_episode),
                                               static_cast<int>(j.members.size()));
      if (added) j.members.emplace_back(num_uavs, nullptr);
      const Trajectory*& slot = j.members[it->second][t->uav];
      if (slot != nullptr) throw std::logic_error("a UAV twice in one world of a round");
      slot = t;
    }
  }
  for (const auto& [key, w] : j.index) {
    for (int u = 0; u < num_uavs; ++u) {
      if (j.members[w][u] == nullptr) {
        throw std::logic_error("group " + std::to_string(key.first) + " episode " +
                               std::to_string(key.second) + " lacks uav " + std::to_string(u));
      }
    }
  }
  return j;
}

AgentLayout AgentLayout::FromConfig(const config::RunConfig& config) {
  const sim::SimParams p = config::ToSimParams(config);
  AgentLayout l;
  l.num_uavs = p.num_uavs;
  l.obs_dim = p.ObsDim();
  l.alloc_dim = p.AllocDim();
  l.slots = p.slots;
  l.replicas = config.run().replicas();
  l.groups = config.run().groups();
  l.share = config.network().share_parameters();
  return l;
}

std::string AlgorithmName(config::Run::Algorithm algorithm) {
  std::string name = config::Run::Algorithm_Name(algorithm);
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return name;
}

std::vector<std::string> AlgorithmNames() {
  std::vector<std::string> names;
  for (int i = config::Run::Algorithm_MIN; i <= config::Run::Algorithm_MAX; ++i) {
    if (config::Run::Algorithm_IsValid(i)) {
      names.push_back(AlgorithmName(static_cast<config::Run::Algorithm>(i)));
    }
  }
  return names;
}

config::Run::Algorithm ParseAlgorithm(const std::string& name) {
  for (int i = config::Run::Algorithm_MIN; i <= config::Run::Algorithm_MAX; ++i) {
    const auto a = static_cast<config::Run::Algorithm>(i);
    if (config::Run::Algorithm_IsValid(i) && AlgorithmName(a) == name) return a;
  }
  std::string known;
  for (const auto& n : AlgorithmNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown algorithm '" + name + "' (expected one of " + known + ")");
}

namespace {

template <typename A>
struct Class {
  using type = A;
};

// The one map from run.algorithm to the class that implements it: `visit` gets a Class<A>.
// MakeAlgorithm builds an A and ActorKindOf reads A's declared actor kind without building one,
// so the actor the workers are told to build is the one the learner's class trains. No default
// case, so that -Wswitch names a new enum value left without a class.
template <typename Visit>
auto WithAlgorithmClass(config::Run::Algorithm algorithm, const Visit& visit) {
  switch (algorithm) {
    case config::Run::DPPOIL:
      return visit(Class<Dppoil>{});
    case config::Run::PPO:
      return visit(Class<Ppo>{});
    case config::Run::MAPPO:
      return visit(Class<Mappo>{});
    case config::Run::DDPG:
      return visit(Class<Ddpg>{});
    case config::Run::MADDPG:
      return visit(Class<Maddpg>{});
  }
  throw std::invalid_argument("run.algorithm: no implementation for " + AlgorithmName(algorithm));
}

}  // namespace

ActorKind ActorKindOf(config::Run::Algorithm algorithm) {
  return WithAlgorithmClass(algorithm, [](auto c) { return decltype(c)::type::kActorKind; });
}

Exploration ExplorationAt(const config::RunConfig& config, std::int64_t version) {
  const config::Exploration& x = config.exploration();
  const double episodes =
      static_cast<double>(version) * config.run().groups() * config.run().replicas();
  Exploration e;
  e.uniform = episodes * config.scenario().slots() < static_cast<double>(x.warmup_transitions());
  double scale = 1.0;
  if (x.sigma_decay_episodes() > 0) {
    const double progress = std::min(1.0, episodes / static_cast<double>(x.sigma_decay_episodes()));
    scale = 1.0 - (1.0 - x.final_sigma_fraction()) * progress;
  }
  e.flight_sigma = x.flight_sigma() * scale;
  e.alloc_logit_sigma = x.alloc_logit_sigma() * scale;
  return e;
}

std::unique_ptr<Algorithm> MakeAlgorithm(const config::RunConfig& config,
                                         const AgentLayout& layout) {
  return WithAlgorithmClass(config.run().algorithm(), [&](auto c) -> std::unique_ptr<Algorithm> {
    return std::make_unique<typename decltype(c)::type>(config, layout);
  });
}

}  // namespace uavmec::rl
