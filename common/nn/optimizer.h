// Adam and global gradient-norm clipping over flat parameter/gradient buffers (see Mlp::params()).
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "nn/types.h"

namespace uavmec::nn {

struct AdamOptions {
  double lr = 5e-4;  // docs/model.md section 7, all networks
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-5;  // CleanRL's PPO choice rather than torch's 1e-8
};

// Adam (Kingma and Ba 2015) as torch.optim.Adam computes it, epsilon added after bias correction:
//   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,
//   p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
// The moments are Scalar buffers of the parameter count; they and the step count are exposed so a
// checkpoint can store and restore the optimiser exactly.
template <typename Scalar>
class Adam {
 public:
  explicit Adam(std::size_t num_params, AdamOptions options = {});

  // One update of params from grads (both num_params() long). Increments step_count().
  void Step(Span<Scalar> params, Span<const Scalar> grads);

  std::size_t num_params() const { return m_.size(); }
  const AdamOptions& options() const { return options_; }
  // Changing the learning rate between steps (a schedule) keeps the moments.
  void set_lr(double lr) { options_.lr = lr; }

  // Checkpoint state: first and second moments and the number of steps taken.
  Span<Scalar> first_moment() { return {m_.data(), m_.size()}; }
  Span<const Scalar> first_moment() const { return {m_.data(), m_.size()}; }
  Span<Scalar> second_moment() { return {v_.data(), v_.size()}; }
  Span<const Scalar> second_moment() const { return {v_.data(), v_.size()}; }
  std::int64_t step_count() const { return step_; }
  void set_step_count(std::int64_t step) { step_ = step; }

  // Zero moments and step count.
  void Reset();

 private:
  AdamOptions options_;
  std::vector<Scalar, Eigen::aligned_allocator<Scalar>> m_;  // aligned: see Mlp::params_
  std::vector<Scalar, Eigen::aligned_allocator<Scalar>> v_;
  std::int64_t step_ = 0;
};

// Global L2 norm of the concatenation of the buffers, accumulated in double.
template <typename Scalar>
double GlobalNorm(std::initializer_list<Span<const Scalar>> buffers);

// Gradient-norm clipping as torch.nn.utils.clip_grad_norm_: if the global norm n of all buffers
// together exceeds max_norm, every buffer is scaled by max_norm / (n + 1e-6). Returns n, the norm
// before clipping (a debug metric worth logging).
template <typename Scalar>
double ClipGradNorm(std::initializer_list<Span<Scalar>> buffers, double max_norm);

inline constexpr double kMaxGradNorm = 0.5;  // docs/model.md section 7

extern template class Adam<float>;
extern template class Adam<double>;

}  // namespace uavmec::nn
