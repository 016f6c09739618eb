#include "nn/optimizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace uavmec::nn {

template <typename Scalar>
Adam<Scalar>::Adam(std::size_t num_params, AdamOptions options)
    : options_(options), m_(num_params, Scalar(0)), v_(num_params, Scalar(0)) {}

template <typename Scalar>
void Adam<Scalar>::Reset() {
  std::fill(m_.begin(), m_.end(), Scalar(0));
  std::fill(v_.begin(), v_.end(), Scalar(0));
  step_ = 0;
}

template <typename Scalar>
void Adam<Scalar>::Step(Span<Scalar> params, Span<const Scalar> grads) {
  if (params.size() != m_.size() || grads.size() != m_.size()) {
    throw std::invalid_argument("Adam::Step: buffer sizes differ from the optimiser's");
  }
  ++step_;
  const double t = static_cast<double>(step_);
  const double bias1 = 1.0 - std::pow(options_.beta1, t);
  const double bias2 = 1.0 - std::pow(options_.beta2, t);
  const Scalar b1 = static_cast<Scalar>(options_.beta1);
  const Scalar b2 = static_cast<Scalar>(options_.beta2);
  const Scalar step_size = static_cast<Scalar>(options_.lr / bias1);
  const Scalar inv_sqrt_bias2 = static_cast<Scalar>(1.0 / std::sqrt(bias2));
  const Scalar eps = static_cast<Scalar>(options_.epsilon);
  auto p = AsVector(params);
  const auto g = AsConstVector(grads);
  auto m = AsVector(first_moment());
  auto v = AsVector(second_moment());
  m = b1 * m + (Scalar(1) - b1) * g;
  v = b2 * v + (Scalar(1) - b2) * g.cwiseAbs2();
  p.array() -= step_size * m.array() / (v.array().sqrt() * inv_sqrt_bias2 + eps);
}

namespace {

// Sum of squares accumulated in double across blocks, each block summed by Eigen's vectorised
// squaredNorm in Scalar: a float-to-double cast per element does not vectorise here and made the
// gradient-norm clip ~7% of an update; blocks of 1024 keep the float rounding error near 1e-7.
template <typename Scalar>
double SquaredNorm(Span<const Scalar> b) {
  constexpr std::size_t kBlock = 1024;
  const auto v = AsConstVector(b);
  double sum = 0.0;
  for (std::size_t i = 0; i < b.size(); i += kBlock) {
    const auto n = static_cast<Eigen::Index>(std::min(kBlock, b.size() - i));
    const auto block = v.segment(static_cast<Eigen::Index>(i), n);
    const double part = static_cast<double>(block.squaredNorm());
    // A diverging gradient (|g| > ~1e19) overflows the float sum; double still holds it, so the
    // clip scales it down instead of zeroing it.
    sum += std::isfinite(part) ? part : block.template cast<double>().squaredNorm();
  }
  return sum;
}

}  // namespace

template <typename Scalar>
double GlobalNorm(std::initializer_list<Span<const Scalar>> buffers) {
  double sum = 0.0;
  for (const Span<const Scalar>& b : buffers) sum += SquaredNorm(b);
  return std::sqrt(sum);
}

template <typename Scalar>
double ClipGradNorm(std::initializer_list<Span<Scalar>> buffers, double max_norm) {
  double sum = 0.0;
  for (const Span<Scalar>& b : buffers) sum += SquaredNorm(Span<const Scalar>(b.data(), b.size()));
  const double norm = std::sqrt(sum);
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0) {
    for (const Span<Scalar>& b : buffers) AsVector(b) *= static_cast<Scalar>(coef);
  }
  return norm;
}

template class Adam<float>;
template class Adam<double>;
template double GlobalNorm<float>(std::initializer_list<Span<const float>>);
template double GlobalNorm<double>(std::initializer_list<Span<const double>>);
template double ClipGradNorm<float>(std::initializer_list<Span<float>>, double);
template double ClipGradNorm<double>(std::initializer_list<Span<double>>, double);

}  // namespace uavmec::nn
