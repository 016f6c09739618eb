// The expert (o, flight, alloc) pairs of one agent: the first `capacity` samples received. Once
// full it takes nothing more, so a sender that keeps publishing (or a stranger) cannot replace
// what the discriminator trains on, and a run's buffer is the same whatever arrives late.
// Observations are kept raw; the agent normalises them with its own normaliser at use time.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "base/rng.h"
#include "checkpoint.pb.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

class ExpertBuffer {
 public:
  ExpertBuffer(int obs_dim, int alloc_dim, int capacity)
      : obs_(obs_dim, capacity), flight_(kFlightDim, capacity), alloc_(alloc_dim, capacity) {}

  int capacity() const { return static_cast<int>(obs_.cols()); }
  int size() const { return size_; }
  bool full() const { return size_ == capacity(); }

  // Dimensions must match (the caller validates). Returns how many samples did not fit.
  int Add(const ExpertSamples& s) {
    int i = 0;
    for (; i < s.count && !full(); ++i, ++size_) {
      obs_.col(size_) = Eigen::Map<const Eigen::VectorXf>(&s.obs[i * obs_.rows()], obs_.rows());
      flight_.col(size_) = Eigen::Map<const Eigen::VectorXf>(&s.flight[i * kFlightDim], kFlightDim);
      alloc_.col(size_) =
          Eigen::Map<const Eigen::VectorXf>(&s.alloc[i * alloc_.rows()], alloc_.rows());
    }
    return s.count - i;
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

  void Save(checkpoint::ExpertState* out) const {
    out->set_size(size_);
    auto put = [this](const Eigen::MatrixXf& m, google::protobuf::RepeatedField<float>* f) {
      f->Assign(m.data(), m.data() + m.rows() * size_);
    };
    put(obs_, out->mutable_obs());
    put(flight_, out->mutable_flight());
    put(alloc_, out->mutable_alloc());
  }
  // Throws std::invalid_argument naming `what` if the state does not fit this buffer.
  void Restore(const checkpoint::ExpertState& in, const std::string& what) {
    const long n = in.size();
    if (n < 0 || n > capacity() || in.obs_size() != obs_.rows() * n ||
        in.flight_size() != flight_.rows() * n || in.alloc_size() != alloc_.rows() * n) {
      throw std::invalid_argument(what + ": expert buffer of " + std::to_string(n) +
                                  " samples does not fit this run's (capacity " +
                                  std::to_string(capacity()) + ")");
    }
    std::copy(in.obs().begin(), in.obs().end(), obs_.data());
    std::copy(in.flight().begin(), in.flight().end(), flight_.data());
    std::copy(in.alloc().begin(), in.alloc().end(), alloc_.data());
    size_ = static_cast<int>(n);
  }

 private:
  Eigen::MatrixXf obs_, flight_, alloc_;
  int size_ = 0;
};

}  // namespace uavmec::rl
