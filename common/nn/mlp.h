// A fully connected network with tanh hidden layers and a linear head, batched over columns:
// Forward maps input_dim x B to output_dim x B with one GEMM per layer.
//
// Storage: every weight and bias lives in one contiguous parameter buffer, layer by layer, each
// layer as its weight matrix (out x in, column-major) followed by its bias (out); the gradients
// live in a second buffer of the same layout. So params() is already the flat array that DDS weight
// messages and checkpoints carry, and an optimiser steps the whole network as one vector.
//
// Allocation: activation and backward buffers are kept per layer with a column capacity that only
// grows, so a steady-state Forward/Backward at any batch size up to the largest seen so far does
// not touch the heap.
#pragma once

#include <cstddef>
#include <vector>

#include "base/rng.h"
#include "nn/init.h"
#include "nn/types.h"

namespace uavmec::nn {

template <typename Scalar>
class Mlp {
 public:
  using Matrix = MatrixX<Scalar>;

  // Where layer l sits in the flat buffers: weight (out x in) at weight_offset, bias (out) at
  // bias_offset == weight_offset + out * in.
  struct LayerShape {
    int in = 0;
    int out = 0;
    std::size_t weight_offset = 0;
    std::size_t bias_offset = 0;
  };

  // sizes = {input, hidden..., output}: at least two entries, all positive, e.g. {82, 64, 64, 2}.
  // Parameters and gradients start at zero; call InitOrthogonal (or write params()) before use.
  explicit Mlp(std::vector<int> sizes);

  const std::vector<int>& sizes() const { return sizes_; }
  int input_dim() const { return sizes_.front(); }
  int output_dim() const { return sizes_.back(); }
  // Number of affine layers (hidden layers + head).
  int num_layers() const { return static_cast<int>(shapes_.size()); }
  const std::vector<LayerShape>& layer_shapes() const { return shapes_; }
  std::size_t num_params() const { return params_.size(); }

  // The flat parameter and gradient buffers (layout above). Stable for the object's lifetime.
  Span<Scalar> params() { return {params_.data(), params_.size()}; }
  Span<const Scalar> params() const { return {params_.data(), params_.size()}; }
  Span<Scalar> grads() { return {grads_.data(), grads_.size()}; }
  Span<const Scalar> grads() const { return {grads_.data(), grads_.size()}; }

  // Views of layer l's parameters and gradients inside the flat buffers.
  MatrixMap<Scalar> weight(int l);
  ConstMatrixMap<Scalar> weight(int l) const;
  VectorMap<Scalar> bias(int l);
  ConstVectorMap<Scalar> bias(int l) const;
  MatrixMap<Scalar> weight_grad(int l);
  VectorMap<Scalar> bias_grad(int l);

  // Orthogonal weights (hidden_gain for hidden layers, head_gain for the last), zero biases.
  void InitOrthogonal(Rng& rng, double head_gain, double hidden_gain = kHiddenGain);

  void ZeroGrad();

  // Grows the buffers to hold batches of up to `batch` columns, so later calls need no allocation.
  void Reserve(Eigen::Index batch);

  // y = f(x) for x of input_dim x B (a matrix or a block of its columns; not copied). Keeps the
  // activations for Backward. The returned view (output_dim x B) stays valid until the next call
  // that runs the network.
  ConstMatrixMap<Scalar> Forward(const ConstMatrixRef<Scalar>& x);

  // Given dy = dL/dy (output_dim x B) at the last Forward, whose input x must be passed again
  // unchanged, adds dL/dtheta to grads(). If dx is not null it is resized to input_dim x B and set
  // to dL/dx (which costs one more GEMM).
  void Backward(const ConstMatrixRef<Scalar>& x, const ConstMatrixRef<Scalar>& dy,
                Matrix* dx = nullptr);

  // Given dy = dL/dy at the last Forward, sets dx (resized to `count` x B) to dL/dx for input rows
  // [first, first + count) and leaves grads() alone: what a network needs when it is a fixed
  // function inside another's loss (the Q critic under the deterministic policy gradient), where
  // Backward's weight gradients would be thrown away. The values are Backward's dx rows to the
  // bit.
  void BackwardToInput(const ConstMatrixRef<Scalar>& dy, Eigen::Index first, Eigen::Index count,
                       Matrix* dx);

  // Double backpropagation, for scalar-output networks (output_dim() == 1), e.g. the GAIL
  // discriminator's gradient penalty.
  //
  // Runs Forward(x) and returns g with g.col(i) = d y_i / d x_i (input_dim x B). The view stays
  // valid until the next call that runs the network.
  ConstMatrixMap<Scalar> InputGradient(const ConstMatrixRef<Scalar>& x);

  // Given dg = dP/dg (input_dim x B) for a loss P of the g returned by the last InputGradient(x)
  // (same x, unchanged), adds dP/dtheta to grads().
  void BackwardInputGradient(const ConstMatrixRef<Scalar>& x, const ConstMatrixRef<Scalar>& dg);

  // Gradient penalty P = coef * mean_i (||g_i|| - target_norm)^2 with g_i = d y_i / d x_i
  // (WGAN-GP, Gulrajani et al. 2017, target_norm 1; target_norm 0 gives the zero-centred form).
  // Adds dP/dtheta to grads() and returns P. Overwrites the activations, so run it after the
  // ordinary Forward/Backward of the same step, not between them. Requires output_dim() == 1.
  Scalar AccumulateGradientPenalty(const ConstMatrixRef<Scalar>& x, Scalar coef,
                                   Scalar target_norm = Scalar(1));

 private:
  // Buffer of `rows` x capacity_ whose first `cols` columns are a contiguous rows x cols matrix.
  static MatrixMap<Scalar> View(Matrix& buffer, Eigen::Index cols) {
    return {buffer.data(), buffer.rows(), cols};
  }
  static ConstMatrixMap<Scalar> ConstView(const Matrix& buffer, Eigen::Index cols) {
    return {buffer.data(), buffer.rows(), cols};
  }
  // Input to layer l: x for the first layer, else the previous layer's activation.
  ConstMatrixRef<Scalar> LayerInput(int l, const ConstMatrixRef<Scalar>& x) const;
  // dL/dz_l during a backward sweep: dy at the head, else the delta PropagateDelta left there.
  ConstMatrixRef<Scalar> Delta(int l, const ConstMatrixRef<Scalar>& dy) const;
  // delta_{l-1} from d = delta_l (l > 0), into delta_[l - 1]: the step Backward and
  // BackwardToInput share.
  void PropagateDelta(int l, const ConstMatrixRef<Scalar>& d);

  std::vector<int> sizes_;
  std::vector<LayerShape> shapes_;
  // 64-byte aligned (AVX-512): Eigen picks its vectorised loop peeling by runtime alignment, so an
  // unaligned buffer would make results depend on where the heap put it, breaking bit-for-bit
  // reproducibility across processes and restarts.
  std::vector<Scalar, Eigen::aligned_allocator<Scalar>> params_;
  std::vector<Scalar, Eigen::aligned_allocator<Scalar>> grads_;

  Eigen::Index capacity_ = 0;  // columns every per-layer buffer below can hold
  Eigen::Index batch_ = 0;     // columns of the last Forward
  std::vector<Matrix> act_;    // act_[l]: output of layer l (tanh applied for hidden layers)
  std::vector<Matrix> delta_;  // Backward: dL/dz_l; InputGradient: dy/dz_l
  // Double backprop (hidden layers only): u_[l] = dy/dh_l, adjoints of u, of delta and of h.
  std::vector<Matrix> u_;
  std::vector<Matrix> u_bar_;
  std::vector<Matrix> delta_bar_;
  std::vector<Matrix> h_bar_;
  Matrix input_grad_;  // g, input_dim x capacity_
  Matrix g_bar_;       // dP/dg for AccumulateGradientPenalty
};

extern template class Mlp<float>;
extern template class Mlp<double>;

}  // namespace uavmec::nn
