#include "nn/mlp.h"

#include <cassert>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace uavmec::nn {

template <typename Scalar>
Mlp<Scalar>::Mlp(std::vector<int> sizes) : sizes_(std::move(sizes)) {
  if (sizes_.size() < 2) throw std::invalid_argument("Mlp: need at least input and output sizes");
  std::size_t offset = 0;
  for (std::size_t l = 0; l + 1 < sizes_.size(); ++l) {
    if (sizes_[l] <= 0 || sizes_[l + 1] <= 0) {
      throw std::invalid_argument("Mlp: layer sizes must be positive");
    }
    LayerShape s;
    s.in = sizes_[l];
    s.out = sizes_[l + 1];
    s.weight_offset = offset;
    s.bias_offset = offset + static_cast<std::size_t>(s.in) * s.out;
    offset = s.bias_offset + s.out;
    shapes_.push_back(s);
  }
  params_.assign(offset, Scalar(0));
  grads_.assign(offset, Scalar(0));
  const int layers = num_layers();
  act_.resize(layers);
  delta_.resize(layers);
  u_.resize(layers - 1);
  u_bar_.resize(layers - 1);
  delta_bar_.resize(layers - 1);
  h_bar_.resize(layers - 1);
}

template <typename Scalar>
MatrixMap<Scalar> Mlp<Scalar>::weight(int l) {
  const LayerShape& s = shapes_[l];
  return {params_.data() + s.weight_offset, s.out, s.in};
}
template <typename Scalar>
ConstMatrixMap<Scalar> Mlp<Scalar>::weight(int l) const {
  const LayerShape& s = shapes_[l];
  return {params_.data() + s.weight_offset, s.out, s.in};
}
template <typename Scalar>
VectorMap<Scalar> Mlp<Scalar>::bias(int l) {
  const LayerShape& s = shapes_[l];
  return {params_.data() + s.bias_offset, s.out};
}
template <typename Scalar>
ConstVectorMap<Scalar> Mlp<Scalar>::bias(int l) const {
  const LayerShape& s = shapes_[l];
  return {params_.data() + s.bias_offset, s.out};
}
template <typename Scalar>
MatrixMap<Scalar> Mlp<Scalar>::weight_grad(int l) {
  const LayerShape& s = shapes_[l];
  return {grads_.data() + s.weight_offset, s.out, s.in};
}
template <typename Scalar>
VectorMap<Scalar> Mlp<Scalar>::bias_grad(int l) {
  const LayerShape& s = shapes_[l];
  return {grads_.data() + s.bias_offset, s.out};
}

template <typename Scalar>
void Mlp<Scalar>::InitOrthogonal(Rng& rng, double head_gain, double hidden_gain) {
  for (int l = 0; l < num_layers(); ++l) {
    OrthogonalInit<Scalar>(weight(l), l + 1 == num_layers() ? head_gain : hidden_gain, rng);
    bias(l).setZero();
  }
}

template <typename Scalar>
void Mlp<Scalar>::ZeroGrad() {
  AsVector(grads()).setZero();
}

template <typename Scalar>
void Mlp<Scalar>::Reserve(Eigen::Index batch) {
  if (batch <= capacity_) return;
  capacity_ = batch;
  const int layers = num_layers();
  for (int l = 0; l < layers; ++l) {
    act_[l].resize(sizes_[l + 1], capacity_);
    delta_[l].resize(sizes_[l + 1], capacity_);
  }
  for (int l = 0; l + 1 < layers; ++l) {
    u_[l].resize(sizes_[l + 1], capacity_);
    u_bar_[l].resize(sizes_[l + 1], capacity_);
    delta_bar_[l].resize(sizes_[l + 1], capacity_);
    h_bar_[l].resize(sizes_[l + 1], capacity_);
  }
  input_grad_.resize(input_dim(), capacity_);
  g_bar_.resize(input_dim(), capacity_);
}

template <typename Scalar>
ConstMatrixRef<Scalar> Mlp<Scalar>::LayerInput(int l, const ConstMatrixRef<Scalar>& x) const {
  if (l == 0) return x;
  return ConstView(act_[l - 1], batch_);
}

template <typename Scalar>
ConstMatrixMap<Scalar> Mlp<Scalar>::Forward(const ConstMatrixRef<Scalar>& x) {
  assert(x.rows() == input_dim());
  const Eigen::Index b = x.cols();
  Reserve(b);
  batch_ = b;
  const int layers = num_layers();
  for (int l = 0; l < layers; ++l) {
    auto z = View(act_[l], b);
    // z_l = W_l h_{l-1} + b_l
    z.noalias() = weight(l) * LayerInput(l, x);
    z.colwise() += bias(l);
    // h_l = tanh(z_l) on hidden layers; the head stays linear.
    if (l + 1 < layers) z.array() = z.array().tanh();
  }
  return ConstView(act_[layers - 1], b);
}

template <typename Scalar>
ConstMatrixRef<Scalar> Mlp<Scalar>::Delta(int l, const ConstMatrixRef<Scalar>& dy) const {
  if (l + 1 == num_layers()) return dy;
  return ConstView(delta_[l], batch_);
}

template <typename Scalar>
void Mlp<Scalar>::PropagateDelta(int l, const ConstMatrixRef<Scalar>& d) {
  // delta_{l-1} = (W_l^T delta_l) * (1 - h_{l-1}^2), tanh' written through its output
  auto prev = View(delta_[l - 1], batch_);
  prev.noalias() = weight(l).transpose() * d;
  prev.array() *= Scalar(1) - View(act_[l - 1], batch_).array().square();
}

template <typename Scalar>
void Mlp<Scalar>::Backward(const ConstMatrixRef<Scalar>& x, const ConstMatrixRef<Scalar>& dy,
                           Matrix* dx) {
  assert(x.cols() == batch_ && dy.cols() == batch_ && dy.rows() == output_dim());
  const Eigen::Index b = batch_;
  const int layers = num_layers();
  for (int l = layers - 1; l >= 0; --l) {
    const ConstMatrixRef<Scalar> d = Delta(l, dy);
    // dL/dW_l = delta_l h_{l-1}^T, dL/db_l = sum over the batch of delta_l
    weight_grad(l).noalias() += d * LayerInput(l, x).transpose();
    bias_grad(l).noalias() += d.rowwise().sum();
    if (l > 0) {
      PropagateDelta(l, d);
    } else if (dx != nullptr) {
      dx->resize(input_dim(), b);
      dx->noalias() = weight(0).transpose() * d;
    }
  }
}

template <typename Scalar>
void Mlp<Scalar>::BackwardToInput(const ConstMatrixRef<Scalar>& dy, Eigen::Index first,
                                  Eigen::Index count, Matrix* dx) {
  assert(dy.cols() == batch_ && dy.rows() == output_dim());
  assert(first >= 0 && count >= 0 && first + count <= input_dim());
  for (int l = num_layers() - 1; l > 0; --l) PropagateDelta(l, Delta(l, dy));
  // The whole input's gradient, then the band: a product over the band's rows alone would cost
  // less but take other kernel paths in Eigen, whose different rounding would change every DDPG
  // and MADDPG run from the ones the weight-gradient version computed.
  auto full = View(input_grad_, batch_);
  full.noalias() = weight(0).transpose() * Delta(0, dy);
  *dx = full.middleRows(first, count);
}

template <typename Scalar>
ConstMatrixMap<Scalar> Mlp<Scalar>::InputGradient(const ConstMatrixRef<Scalar>& x) {
  if (output_dim() != 1) throw std::logic_error("Mlp::InputGradient needs a scalar output");
  Forward(x);
  const Eigen::Index b = batch_;
  const int layers = num_layers();
  auto g = View(input_grad_, b);
  if (layers == 1) {
    // A linear map: dy/dx = W_0^T for every sample.
    g.colwise() = weight(0).row(0).transpose();
    return ConstView(input_grad_, b);
  }
  // u_{L-2} = dy/dh_{L-2} = W_{L-1}^T for every sample.
  View(u_[layers - 2], b).colwise() = weight(layers - 1).row(0).transpose();
  for (int l = layers - 2; l >= 0; --l) {
    // delta_l = dy/dz_l = s_l * u_l, s_l = 1 - h_l^2
    auto delta = View(delta_[l], b);
    delta.array() = View(u_[l], b).array() * (Scalar(1) - View(act_[l], b).array().square());
    // u_{l-1} = W_l^T delta_l, u_{-1} = g
    auto below = l > 0 ? View(u_[l - 1], b) : g;
    below.noalias() = weight(l).transpose() * delta;
  }
  return ConstView(input_grad_, b);
}

// Reverse mode through InputGradient's computation. The backward sweep above is, per layer l
// (hidden, top down): s_l = 1 - h_l^2, delta_l = s_l * u_l, u_{l-1} = W_l^T delta_l, starting from
// u_{L-2} = W_{L-1}^T. Its adjoint runs bottom up from u_bar_{-1} = dg:
//   W_bar_l += delta_l u_bar_{l-1}^T,  delta_bar_l = W_l u_bar_{l-1},
//   u_bar_l = delta_bar_l * s_l,       h_bar_l = -2 h_l * delta_bar_l * u_l,
// then W_bar_{L-1} += sum_i u_bar_{L-2,i}^T. The h_bar_l flow back through the forward pass
// h_l = tanh(W_l h_{l-1} + b_l) top down: z_bar_l = h_bar_l * s_l, W_bar_l += z_bar_l h_{l-1}^T,
// b_bar_l += sum_i z_bar_l, h_bar_{l-1} += W_l^T z_bar_l. The head bias does not affect g.
template <typename Scalar>
void Mlp<Scalar>::BackwardInputGradient(const ConstMatrixRef<Scalar>& x,
                                        const ConstMatrixRef<Scalar>& dg) {
  assert(x.cols() == batch_ && dg.cols() == batch_ && dg.rows() == input_dim());
  const Eigen::Index b = batch_;
  const int layers = num_layers();
  if (layers == 1) {
    weight_grad(0).row(0).noalias() += dg.rowwise().sum().transpose();
    return;
  }
  for (int l = 0; l + 1 < layers; ++l) {
    const ConstMatrixRef<Scalar> u_bar_below =
        l == 0 ? dg : ConstMatrixRef<Scalar>(View(u_bar_[l - 1], b));
    const auto delta = View(delta_[l], b);
    const auto h = View(act_[l], b);
    weight_grad(l).noalias() += delta * u_bar_below.transpose();
    auto delta_bar = View(delta_bar_[l], b);
    delta_bar.noalias() = weight(l) * u_bar_below;
    View(u_bar_[l], b).array() = delta_bar.array() * (Scalar(1) - h.array().square());
    View(h_bar_[l], b).array() =
        Scalar(-2) * h.array() * delta_bar.array() * View(u_[l], b).array();
  }
  weight_grad(layers - 1).row(0).noalias() +=
      View(u_bar_[layers - 2], b).rowwise().sum().transpose();
  for (int l = layers - 2; l >= 0; --l) {
    // z_bar_l = h_bar_l * s_l, in place.
    auto z_bar = View(h_bar_[l], b);
    z_bar.array() *= Scalar(1) - View(act_[l], b).array().square();
    weight_grad(l).noalias() += z_bar * LayerInput(l, x).transpose();
    bias_grad(l).noalias() += z_bar.rowwise().sum();
    if (l > 0) View(h_bar_[l - 1], b).noalias() += weight(l).transpose() * z_bar;
  }
}

template <typename Scalar>
Scalar Mlp<Scalar>::AccumulateGradientPenalty(const ConstMatrixRef<Scalar>& x, Scalar coef,
                                              Scalar target_norm) {
  const auto g = InputGradient(x);
  const Eigen::Index b = batch_;
  auto g_bar = View(g_bar_, b);
  Scalar penalty = 0;
  for (Eigen::Index i = 0; i < b; ++i) {
    const Scalar norm = g.col(i).norm();
    const Scalar gap = norm - target_norm;
    penalty += gap * gap;
    // dP/dg_i = coef * 2 (||g_i|| - t) g_i / (B ||g_i||); zero (a subgradient) at g_i = 0.
    const Scalar scale = norm > Scalar(0) ? Scalar(2) * coef * gap / (Scalar(b) * norm) : Scalar(0);
    g_bar.col(i) = scale * g.col(i);
  }
  BackwardInputGradient(x, g_bar);
  return coef * penalty / Scalar(b);
}

template class Mlp<float>;
template class Mlp<double>;

}  // namespace uavmec::nn
