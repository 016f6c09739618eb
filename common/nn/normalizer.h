// Running statistics for observation normalisation and return scaling (the CleanRL / SB3
// VecNormalize tricks PPO depends on). Accumulators are double; normalised values are float or
// double. The whole state is exposed so a checkpoint can restore it exactly, and so it can travel
// with the policy weights (Sample Factory keeps the normaliser inside the model for that reason).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "nn/types.h"

namespace uavmec::nn {

// Per-dimension running mean and (population) variance by the parallel form of Welford's
// algorithm (Chan, Golub and LeVeque 1979), so statistics of separate batches, or of separate
// processes, merge exactly.
class RunningMeanStd {
 public:
  static constexpr double kEpsilon = 1e-8;  // inside the square root of the variance
  static constexpr double kClip = 10.0;     // normalised values are clipped to [-10, 10]

  explicit RunningMeanStd(int dim);

  int dim() const { return static_cast<int>(mean_.size()); }
  double count() const { return count_; }
  ConstVectorMap<double> mean() const { return {mean_.data(), dim()}; }
  // Sum of squared deviations from the mean, per dimension.
  ConstVectorMap<double> m2() const { return {m2_.data(), dim()}; }
  // Population variance m2 / count; 1 before any data, so normalising is then a no-op shift.
  double Variance(int d) const { return count_ > 0.0 ? m2_[d] / count_ : 1.0; }

  // Adds the columns of x (dim x B) to the statistics.
  void Update(const ConstMatrixRef<float>& x);
  void Update(const ConstMatrixRef<double>& x);

  // Adds another normaliser's statistics, as if its data had been passed to Update here.
  void Merge(const RunningMeanStd& other);

  // out = clip((x - mean) / sqrt(var + 1e-8), -10, 10); out resized to x's shape. Does not
  // change the statistics (call Update for that).
  void Normalize(const ConstMatrixRef<float>& x, MatrixX<float>* out) const;
  void Normalize(const ConstMatrixRef<double>& x, MatrixX<double>* out) const;

  // Checkpoint state: count, and mean and m2 as dim() values each.
  void SetState(double count, Span<const double> mean, Span<const double> m2);

 private:
  template <typename Scalar>
  void UpdateImpl(const ConstMatrixRef<Scalar>& x);
  template <typename Scalar>
  void NormalizeImpl(const ConstMatrixRef<Scalar>& x, MatrixX<Scalar>* out) const;
  // Merges (n, mean, m2) of a batch into the running statistics.
  void MergeMoments(double n, const double* mean, const double* m2);
  void RefreshScale();

  double count_ = 0.0;
  std::vector<double> mean_;
  std::vector<double> m2_;
  Eigen::VectorXd inv_std_;  // 1 / sqrt(var + eps), kept in step with the statistics
  Eigen::VectorXd batch_mean_;
  Eigen::VectorXd batch_m2_;
};

// Reward scaling as SB3's VecNormalize (norm_reward) and gym's NormalizeReward do it: a running
// discounted return R <- gamma R + r per environment, the running variance of R over all
// environments and steps, and rewards divided by sqrt(var(R) + 1e-8) and clipped to [-10, 10]
// (no mean subtraction, so the sign of rewards is kept). R restarts at 0 after a done.
class ReturnScaler {
 public:
  explicit ReturnScaler(int num_envs, double gamma = 0.99);

  int num_envs() const { return static_cast<int>(returns_.size()); }
  double gamma() const { return gamma_; }

  // One step of all environments: R_e <- gamma R_e + reward_e, adds the new R to the statistics,
  // then zeroes R_e where done_e. rewards and dones have num_envs() entries.
  void Update(Span<const double> rewards, Span<const std::uint8_t> dones);

  // reward / sqrt(var(R) + 1e-8), clipped to [-10, 10].
  double Scale(double reward) const;
  double Std() const;

  // Checkpoint state: the statistics of R and the running returns.
  const RunningMeanStd& return_stats() const { return stats_; }
  RunningMeanStd& mutable_return_stats() { return stats_; }
  Span<double> returns() { return {returns_.data(), returns_.size()}; }
  Span<const double> returns() const { return {returns_.data(), returns_.size()}; }

 private:
  double gamma_;
  RunningMeanStd stats_;
  std::vector<double> returns_;
  Eigen::MatrixXd column_;  // 1 x num_envs view of returns_ for the update
};

}  // namespace uavmec::nn
