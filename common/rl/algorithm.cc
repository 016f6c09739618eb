#include "rl/algorithm.h"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "config/config.h"
#include "rl/dppoil.h"
#include "rl/mappo.h"
#include "rl/ppo.h"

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

std::unique_ptr<Algorithm> MakeAlgorithm(const config::RunConfig& config,
                                         const AgentLayout& layout) {
  switch (config.run().algorithm()) {
    case config::Run::DPPOIL:
      return std::make_unique<Dppoil>(config, layout);
    case config::Run::PPO:
      return std::make_unique<Ppo>(config, layout);
    case config::Run::MAPPO:
      return std::make_unique<Mappo>(config, layout);
  }
  throw std::invalid_argument("run.algorithm: no implementation for " +
                              AlgorithmName(config.run().algorithm()));
}

}  // namespace uavmec::rl
