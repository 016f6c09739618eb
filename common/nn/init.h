// Weight initialisation. Orthogonal initialisation is the PPO default (CleanRL's layer_init):
// hidden layers with gain sqrt(2), the policy head with 0.01 so the initial policy is near its
// prior, the critic head with 1.
#pragma once

#include <Eigen/Core>

#include "base/rng.h"
#include "nn/types.h"

namespace uavmec::nn {

inline constexpr double kHiddenGain = 1.4142135623730951;  // sqrt(2), for tanh/ReLU hidden layers
inline constexpr double kPolicyHeadGain = 0.01;
inline constexpr double kCriticHeadGain = 1.0;

// Overwrites w (rows x cols) with gain * Q, Q from the QR decomposition of a standard Gaussian
// matrix with the signs of R's diagonal folded into Q, as torch.nn.init.orthogonal_ does. Q has
// orthonormal columns when rows >= cols (W^T W = gain^2 I) and orthonormal rows otherwise
// (W W^T = gain^2 I). Draws rows * cols normals from rng, computes in double.
template <typename Scalar>
void OrthogonalInit(Eigen::Ref<MatrixX<Scalar>> w, double gain, Rng& rng);

}  // namespace uavmec::nn
