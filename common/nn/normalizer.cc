#include "nn/normalizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace uavmec::nn {

RunningMeanStd::RunningMeanStd(int dim)
    : mean_(dim, 0.0), m2_(dim, 0.0), inv_std_(dim), batch_mean_(dim), batch_m2_(dim) {
  if (dim <= 0) throw std::invalid_argument("RunningMeanStd: dim must be positive");
  RefreshScale();
}

void RunningMeanStd::RefreshScale() {
  for (int d = 0; d < dim(); ++d) inv_std_[d] = 1.0 / std::sqrt(Variance(d) + kEpsilon);
}

void RunningMeanStd::MergeMoments(double n, const double* mean, const double* m2) {
  if (n <= 0.0) return;
  const double total = count_ + n;
  for (int d = 0; d < dim(); ++d) {
    // Chan et al.: delta = mean_b - mean_a, mean = mean_a + delta n_b / n,
    // m2 = m2_a + m2_b + delta^2 n_a n_b / n
    const double delta = mean[d] - mean_[d];
    mean_[d] += delta * n / total;
    m2_[d] += m2[d] + delta * delta * count_ * n / total;
  }
  count_ = total;
  RefreshScale();
}

template <typename Scalar>
void RunningMeanStd::UpdateImpl(const ConstMatrixRef<Scalar>& x) {
  if (x.rows() != dim()) throw std::invalid_argument("RunningMeanStd::Update: wrong row count");
  const Eigen::Index n = x.cols();
  if (n == 0) return;
  // Two passes over the batch in double: its own mean, then its sum of squared deviations.
  batch_mean_ = x.template cast<double>().rowwise().sum() / static_cast<double>(n);
  batch_m2_ = (x.template cast<double>().colwise() - batch_mean_).rowwise().squaredNorm();
  MergeMoments(static_cast<double>(n), batch_mean_.data(), batch_m2_.data());
}

void RunningMeanStd::Update(const ConstMatrixRef<float>& x) { UpdateImpl<float>(x); }
void RunningMeanStd::Update(const ConstMatrixRef<double>& x) { UpdateImpl<double>(x); }

void RunningMeanStd::Merge(const RunningMeanStd& other) {
  if (other.dim() != dim()) throw std::invalid_argument("RunningMeanStd::Merge: dims differ");
  MergeMoments(other.count_, other.mean_.data(), other.m2_.data());
}

template <typename Scalar>
void RunningMeanStd::NormalizeImpl(const ConstMatrixRef<Scalar>& x, MatrixX<Scalar>* out) const {
  if (x.rows() != dim()) throw std::invalid_argument("RunningMeanStd::Normalize: wrong row count");
  out->resize(x.rows(), x.cols());
  const ConstVectorMap<double> mean(mean_.data(), dim());
  // clip((x - mu) / sqrt(var + eps), -10, 10)
  out->array() = ((x.template cast<double>().colwise() - mean).array().colwise() * inv_std_.array())
                     .cwiseMax(-kClip)
                     .cwiseMin(kClip)
                     .template cast<Scalar>();
}

void RunningMeanStd::Normalize(const ConstMatrixRef<float>& x, MatrixX<float>* out) const {
  NormalizeImpl<float>(x, out);
}
void RunningMeanStd::Normalize(const ConstMatrixRef<double>& x, MatrixX<double>* out) const {
  NormalizeImpl<double>(x, out);
}

void RunningMeanStd::SetState(double count, Span<const double> mean, Span<const double> m2) {
  if (mean.size() != mean_.size() || m2.size() != m2_.size() || count < 0.0) {
    throw std::invalid_argument("RunningMeanStd::SetState: state does not match dim");
  }
  count_ = count;
  std::copy(mean.begin(), mean.end(), mean_.begin());
  std::copy(m2.begin(), m2.end(), m2_.begin());
  RefreshScale();
}

ReturnScaler::ReturnScaler(int num_envs, double gamma)
    : gamma_(gamma), stats_(1), returns_(num_envs, 0.0), column_(1, num_envs) {}

void ReturnScaler::Update(Span<const double> rewards, Span<const std::uint8_t> dones) {
  if (rewards.size() != returns_.size() || dones.size() != returns_.size()) {
    throw std::invalid_argument("ReturnScaler::Update: expected one reward and done per env");
  }
  for (std::size_t e = 0; e < returns_.size(); ++e) {
    // R <- gamma R + r
    returns_[e] = gamma_ * returns_[e] + rewards[e];
    column_(0, static_cast<Eigen::Index>(e)) = returns_[e];
  }
  stats_.Update(ConstMatrixRef<double>(column_));
  for (std::size_t e = 0; e < returns_.size(); ++e) {
    if (dones[e]) returns_[e] = 0.0;
  }
}

double ReturnScaler::Std() const {
  return std::sqrt(stats_.Variance(0) + RunningMeanStd::kEpsilon);
}

double ReturnScaler::Scale(double reward) const {
  return std::clamp(reward / Std(), -RunningMeanStd::kClip, RunningMeanStd::kClip);
}

}  // namespace uavmec::nn
