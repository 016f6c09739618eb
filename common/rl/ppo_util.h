// Small pieces the PPO-family updates share (ppo.cc, gail.cc, mappo.cc).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <initializer_list>
#include <utility>
#include <vector>

#include "base/rng.h"
#include "config.pb.h"
#include "nn/optimizer.h"
#include "nn/types.h"

namespace uavmec::rl {

inline nn::AdamOptions AdamFrom(const config::Network& n) {
  nn::AdamOptions o;
  o.lr = n.learning_rate();
  o.epsilon = n.adam_epsilon();
  return o;
}

template <typename T>
nn::Span<T> SpanOf(Eigen::Matrix<T, Eigen::Dynamic, 1>& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

// Splits n columns into `parts` contiguous chunks of nearly equal size: chunk k is [begin, end).
inline std::pair<int, int> Chunk(int n, int parts, int k) {
  return {static_cast<int>(static_cast<long>(n) * k / parts),
          static_cast<int>(static_cast<long>(n) * (k + 1) / parts)};
}

// Fisher-Yates, from the agent's own stream.
inline void Shuffle(std::vector<int>& v, Rng& rng) {
  for (int i = static_cast<int>(v.size()) - 1; i > 0; --i) {
    const int j = static_cast<int>(rng.Next() % static_cast<std::uint64_t>(i + 1));
    std::swap(v[i], v[j]);
  }
}

inline double Mean(const Eigen::RowVectorXf& v) { return v.size() ? v.cast<double>().mean() : 0.0; }

// Divides each accumulated figure by the number of steps that added to it.
inline void AverageOver(std::initializer_list<double*> values, int n) {
  for (double* v : values) *v /= std::max(n, 1);
}

// Explained variance of a critic's values before the update: 1 - Var(R - V) / Var(R).
inline double ExplainedVariance(const Eigen::RowVectorXf& returns,
                                const Eigen::RowVectorXf& values) {
  const Eigen::RowVectorXd ret = returns.cast<double>(), res = ret - values.cast<double>();
  const double var_ret = (ret.array() - ret.mean()).square().mean();
  const double var_res = (res.array() - res.mean()).square().mean();
  return var_ret > 0 ? 1.0 - var_res / var_ret : 0.0;
}

// The RNG stream of agent a: its initialisation, shuffles and samples.
inline std::uint64_t AgentSeed(const config::RunConfig& config, int agent) {
  return HashSeed({config.run().seed(), 0xa9e47u, static_cast<std::uint64_t>(agent)});
}

}  // namespace uavmec::rl
