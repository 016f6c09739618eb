// The expert (o, flight, alloc) pairs of one agent: a ring that keeps the newest `capacity`
// samples. Observations are kept raw; the agent normalises them with its own normaliser at use
// time.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "base/rng.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

class ExpertBuffer {
 public:
  ExpertBuffer(int obs_dim, int alloc_dim, int capacity)
      : obs_(obs_dim, capacity), flight_(kFlightDim, capacity), alloc_(alloc_dim, capacity) {}

  int capacity() const { return static_cast<int>(obs_.cols()); }
  int size() const { return size_; }
  bool full() const { return size_ == capacity(); }
  std::int64_t received() const { return received_; }

  // Dimensions must match (the caller validates); the oldest samples are overwritten.
  void Add(const ExpertSamples& s) {
    for (int i = 0; i < s.count; ++i) {
      obs_.col(next_) = Eigen::Map<const Eigen::VectorXf>(&s.obs[i * obs_.rows()], obs_.rows());
      flight_.col(next_) = Eigen::Map<const Eigen::VectorXf>(&s.flight[i * kFlightDim], kFlightDim);
      alloc_.col(next_) =
          Eigen::Map<const Eigen::VectorXf>(&s.alloc[i * alloc_.rows()], alloc_.rows());
      next_ = (next_ + 1) % capacity();
      if (size_ < capacity()) ++size_;
      ++received_;
    }
  }

  // Fills columns of obs/flight/alloc with `count` samples drawn uniformly with replacement.
  void Sample(Rng& rng, int count, Eigen::MatrixXf* obs, Eigen::MatrixXf* flight,
              Eigen::MatrixXf* alloc) const {
    obs->resize(obs_.rows(), count);
    flight->resize(flight_.rows(), count);
    alloc->resize(alloc_.rows(), count);
    for (int i = 0; i < count; ++i) {
      const int j = static_cast<int>(rng.Next() % static_cast<std::uint64_t>(size_));
      obs->col(i) = obs_.col(j);
      flight->col(i) = flight_.col(j);
      alloc->col(i) = alloc_.col(j);
    }
  }

  const Eigen::MatrixXf& obs() const { return obs_; }

 private:
  Eigen::MatrixXf obs_, flight_, alloc_;
  int size_ = 0, next_ = 0;
  std::int64_t received_ = 0;
};

}  // namespace uavmec::rl
