// The two policies of one UAV (docs/model.md section 7) with the observation normaliser they read
// through: what a rollout worker needs and what PolicyWeights carries.
//   flight: obs -> 64 -> 64 (tanh) -> mean of a 2-D Gaussian, state-independent log-std
//   alloc:  obs -> 64 -> 64 (tanh) -> z, Dirichlet concentrations softplus(z) + 1e-3
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "base/rng.h"
#include "nn/mlp.h"
#include "nn/normalizer.h"
#include "rl/trajectory.h"

namespace uavmec::rl {

// {input, hidden x layers, output}.
std::vector<int> LayerSizes(int input, int hidden, int layers, int output);

class Actor {
 public:
  Actor(int obs_dim, int alloc_dim, int hidden, int layers);

  int obs_dim() const { return flight_.input_dim(); }
  int alloc_dim() const { return alloc_.output_dim(); }

  // Orthogonal init, gain 0.01 on both policy heads (near-uniform first actions).
  void Init(Rng& rng, double initial_log_std);

  // Acts for `batch` raw observations (obs_dim x batch, column-major). With rng it samples and
  // writes the behaviour log-probs; without (rng == nullptr) it acts deterministically with the
  // Gaussian mean and the Dirichlet mean, and logp_* may be null.
  void Act(const float* obs, int batch, Rng* rng, float* flight, float* alloc, float* logp_flight,
           float* logp_alloc);

  ActorWeights ExportWeights(int uav, std::int64_t version) const;
  // Throws std::invalid_argument naming the mismatch if the shapes differ from this actor's.
  void ImportWeights(const ActorWeights& weights);

  nn::Mlp<float>& flight() { return flight_; }
  nn::Mlp<float>& alloc() { return alloc_; }
  Eigen::VectorXf& log_std() { return log_std_; }
  nn::RunningMeanStd& obs_norm() { return obs_norm_; }
  const nn::RunningMeanStd& obs_norm() const { return obs_norm_; }

 private:
  nn::Mlp<float> flight_, alloc_;
  Eigen::VectorXf log_std_;
  nn::RunningMeanStd obs_norm_;
  Eigen::MatrixXf obs_n_, flight_sample_, alloc_sample_;
  Eigen::RowVectorXf logp_;
};

}  // namespace uavmec::rl
