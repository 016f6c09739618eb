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

// How a deterministic actor explores while it collects data (docs/model.md section 9): Gaussian
// noise on the tanh flight action (then clipped to [-1, 1]) and on the allocation logits before
// the softmax, or, during the warm-up, uniform random actions (flight uniform in [-1, 1]^2,
// allocation from Dirichlet(1)). A stochastic actor ignores it.
struct Exploration {
  double flight_sigma = 0;
  double alloc_logit_sigma = 0;
  bool uniform = false;
};

class Actor {
 public:
  Actor(int obs_dim, int alloc_dim, int hidden, int layers,
        ActorKind kind = ActorKind::kStochastic);

  ActorKind kind() const { return kind_; }
  void set_exploration(const Exploration& e) { exploration_ = e; }

  int obs_dim() const { return flight_.input_dim(); }
  int alloc_dim() const { return alloc_.output_dim(); }

  // Orthogonal init, gain 0.01 on both policy heads (near-uniform first actions).
  void Init(Rng& rng, double initial_log_std);

  // Acts for `batch` raw observations (obs_dim x batch, column-major). With rng it samples (a
  // stochastic actor) or explores (a deterministic one, as set_exploration says) and writes the
  // behaviour log-probs (0 for a deterministic actor, which has none); without (rng == nullptr)
  // it acts deterministically: the Gaussian and Dirichlet means, or the noiseless tanh / softmax
  // heads. logp_* may then be null.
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
  ActorKind kind_;
  Exploration exploration_;
  nn::Mlp<float> flight_, alloc_;
  Eigen::VectorXf log_std_;
  nn::RunningMeanStd obs_norm_;
  Eigen::MatrixXf obs_n_, flight_sample_, alloc_sample_;
  Eigen::RowVectorXf logp_;
  std::vector<double> simplex_;  // one allocation point being normalised

  void ActDeterministic(int batch, Rng* rng, Eigen::Map<Eigen::MatrixXf>* flight_out,
                        Eigen::Map<Eigen::MatrixXf>* alloc_out);
};

}  // namespace uavmec::rl
