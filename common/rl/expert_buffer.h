// The expert (o, a1, a2) pairs of one agent: a ring that keeps the newest `capacity` samples.
// Observations are kept raw; the agent normalises them with its own normaliser at use time.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "base/rng.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

class ExpertBuffer {
 public:
  ExpertBuffer(int obs_dim, int alloc_dim, int capacity)
      : obs_(obs_dim, capacity), a1_(kFlightDim, capacity), a2_(alloc_dim, capacity) {}

  int capacity() const { return static_cast<int>(obs_.cols()); }
  int size() const { return size_; }
  bool full() const { return size_ == capacity(); }
  std::int64_t received() const { return received_; }

  // Dimensions must match (the caller validates); the oldest samples are overwritten.
  void Add(const ExpertSamples& s) {
    for (int i = 0; i < s.count; ++i) {
      obs_.col(next_) = Eigen::Map<const Eigen::VectorXf>(&s.obs[i * obs_.rows()], obs_.rows());
      a1_.col(next_) = Eigen::Map<const Eigen::VectorXf>(&s.a1[i * kFlightDim], kFlightDim);
      a2_.col(next_) = Eigen::Map<const Eigen::VectorXf>(&s.a2[i * a2_.rows()], a2_.rows());
      next_ = (next_ + 1) % capacity();
      if (size_ < capacity()) ++size_;
      ++received_;
    }
  }

  // Fills columns of obs/a1/a2 with `count` samples drawn uniformly with replacement.
  void Sample(Rng& rng, int count, Eigen::MatrixXf* obs, Eigen::MatrixXf* a1,
              Eigen::MatrixXf* a2) const {
    obs->resize(obs_.rows(), count);
    a1->resize(a1_.rows(), count);
    a2->resize(a2_.rows(), count);
    for (int i = 0; i < count; ++i) {
      const int j = static_cast<int>(rng.Next() % static_cast<std::uint64_t>(size_));
      obs->col(i) = obs_.col(j);
      a1->col(i) = a1_.col(j);
      a2->col(i) = a2_.col(j);
    }
  }

  const Eigen::MatrixXf& obs() const { return obs_; }

 private:
  Eigen::MatrixXf obs_, a1_, a2_;
  int size_ = 0, next_ = 0;
  std::int64_t received_ = 0;
};

}  // namespace uavmec::rl
