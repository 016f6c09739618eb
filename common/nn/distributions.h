// The two action distributions of docs/model.md section 7, batched over columns (column i is sample
// i). Each computes what PPO needs: sampling, log-probabilities and entropies, and the gradients of
// a weighted sum of those w.r.t. the network outputs, to feed Mlp::Backward.
//
// Gradient convention: given per-sample weights w (1 x B), typically w_i = dL/dlogp_i, the
// *Grad functions overwrite (not accumulate) their outputs with d(sum_i w_i f_i)/d(input).
#pragma once

#include <vector>

#include "base/rng.h"
#include "nn/types.h"

namespace uavmec::nn {

// Diagonal Gaussian with a state-independent log standard deviation (one parameter per action
// dimension, shared by all samples), as in PPO for continuous control. The flight action a1 is
// sampled unclipped and its log-prob taken unclipped; the environment clips.
template <typename Scalar>
class DiagGaussian {
 public:
  using Matrix = MatrixX<Scalar>;
  using Vector = VectorX<Scalar>;
  using RowVector = RowVectorX<Scalar>;

  // a = mean + exp(log_std) * eps, eps ~ N(0, I) drawn from rng column by column. mean is D x B,
  // log_std D; action is resized to D x B.
  static void Sample(const ConstMatrixRef<Scalar>& mean, const ConstVectorRef<Scalar>& log_std,
                     Rng& rng, Matrix* action);

  // logp_i = sum_d [-(a_di - mu_di)^2 / (2 sigma_d^2) - log sigma_d - log(2 pi) / 2]; logp 1 x B.
  static void LogProb(const ConstMatrixRef<Scalar>& mean, const ConstVectorRef<Scalar>& log_std,
                      const ConstMatrixRef<Scalar>& action, RowVector* logp);

  // H = sum_d [log sigma_d + (1 + log(2 pi)) / 2], the same for every sample.
  static Scalar Entropy(const ConstVectorRef<Scalar>& log_std);

  // For L = sum_i w_i logp_i:
  //   dmean_di = w_i (a_di - mu_di) / sigma_d^2                    (D x B),
  //   dlog_std_d = sum_i w_i [(a_di - mu_di)^2 / sigma_d^2 - 1]    (D).
  static void LogProbGrad(const ConstMatrixRef<Scalar>& mean, const ConstVectorRef<Scalar>& log_std,
                          const ConstMatrixRef<Scalar>& action, const ConstRowVectorRef<Scalar>& w,
                          Matrix* dmean, Vector* dlog_std);

  // For L = w H: dlog_std_d = w (dH/dlog sigma_d = 1).
  static void EntropyGrad(const ConstVectorRef<Scalar>& log_std, Scalar w, Vector* dlog_std);
};

// Components a Dirichlet may have (scratch is on the stack); more throws std::invalid_argument.
inline constexpr int kMaxDirichletComponents = 64;

// What log p, H and their gradients share, per component (k + K i for column i): alpha, its
// derivative sigmoid(z), psi(alpha) and log x, and per column alpha_0 and psi(alpha_0).
// LogProbEntropy fills it and LogProbEntropyGrad on the same z and x reads it back, so a PPO
// minibatch evaluates each softplus, digamma and log once instead of twice; the values are the
// very doubles either call would compute, so results do not change by a bit. Vectors keep their
// capacity, so a steady-state update does not touch the heap.
struct DirichletTerms {
  Eigen::Index components = 0, columns = 0;
  std::vector<double> alpha, dalpha, psi, log_x;
  std::vector<double> alpha0, psi0;
};

// Dirichlet over the (S+1)-simplex with concentrations alpha = softplus(z) + 1e-3 from the network
// head z (K x B). Sampling draws Gamma variates in double (in log space for alpha < 1, so tiny
// concentrations do not underflow to an all-zero draw), normalises, clamps each component to at
// least 1e-6 and renormalises, so a float32 sample never holds an exact 0 and log x stays finite.
// lgamma, digamma and trigamma are evaluated in double, eight arguments at a time
// (nn/special_functions.h).
template <typename Scalar>
class Dirichlet {
 public:
  using Matrix = MatrixX<Scalar>;
  using RowVector = RowVectorX<Scalar>;

  static constexpr double kConcentrationOffset = 1e-3;
  static constexpr double kComponentFloor = 1e-6;

  // alpha = softplus(z) + 1e-3; alpha resized to K x B.
  static void Concentrations(const ConstMatrixRef<Scalar>& z, Matrix* alpha);

  // One sample per column; x resized to K x B. Each column is strictly inside the simplex.
  static void Sample(const ConstMatrixRef<Scalar>& z, Rng& rng, Matrix* x);

  // E[x] = alpha / sum(alpha), the deterministic evaluation action.
  static void Mean(const ConstMatrixRef<Scalar>& z, Matrix* mean);

  // log p(x) = lgamma(alpha_0) - sum_k lgamma(alpha_k) + sum_k (alpha_k - 1) log x_k,
  // alpha_0 = sum_k alpha_k. x must be inside the simplex (e.g. from Sample).
  static void LogProb(const ConstMatrixRef<Scalar>& z, const ConstMatrixRef<Scalar>& x,
                      RowVector* logp);

  // H = sum_k lgamma(alpha_k) - lgamma(alpha_0) + (alpha_0 - K) psi(alpha_0)
  //     - sum_k (alpha_k - 1) psi(alpha_k).
  static void Entropy(const ConstMatrixRef<Scalar>& z, RowVector* entropy);

  // Both at once, sharing log B(alpha); either output may be null (x is unused without logp).
  // With `keep`, both outputs are required and the shared terms are stored there for
  // LogProbEntropyGrad.
  static void LogProbEntropy(const ConstMatrixRef<Scalar>& z, const ConstMatrixRef<Scalar>& x,
                             RowVector* logp, RowVector* entropy, DirichletTerms* keep = nullptr);

  // For L = sum_i w_i logp_i, through dalpha_k/dz_k = sigmoid(z_k):
  //   dlogp/dalpha_k = psi(alpha_0) - psi(alpha_k) + log x_k.
  static void LogProbGrad(const ConstMatrixRef<Scalar>& z, const ConstMatrixRef<Scalar>& x,
                          const ConstRowVectorRef<Scalar>& w, Matrix* dz);

  // For L = sum_i w_i H_i:
  //   dH/dalpha_k = (alpha_0 - K) psi'(alpha_0) - (alpha_k - 1) psi'(alpha_k).
  static void EntropyGrad(const ConstMatrixRef<Scalar>& z, const ConstRowVectorRef<Scalar>& w,
                          Matrix* dz);

  // Both at once, L = sum_i (w_logp_i logp_i + w_entropy_i H_i), sharing the digamma calls: the
  // form a PPO minibatch wants.
  // `kept`, if given, must come from LogProbEntropy on this z and x.
  static void LogProbEntropyGrad(const ConstMatrixRef<Scalar>& z, const ConstMatrixRef<Scalar>& x,
                                 const ConstRowVectorRef<Scalar>& w_logp,
                                 const ConstRowVectorRef<Scalar>& w_entropy, Matrix* dz,
                                 const DirichletTerms* kept = nullptr);

 private:
  // dz for L = sum_i (w_logp_i logp_i + w_entropy_i H_i); a null weight drops its term.
  static void Gradient(const ConstMatrixRef<Scalar>& z, const ConstMatrixRef<Scalar>& x,
                       const Scalar* w_logp, const Scalar* w_entropy, Eigen::Index w_logp_stride,
                       Eigen::Index w_entropy_stride, Matrix* dz,
                       const DirichletTerms* kept = nullptr);
};

// softplus(z) = log(1 + e^z), without overflow for large |z|.
double Softplus(double z);
// sigmoid(z) = 1 / (1 + e^-z) = d softplus / dz.
double Sigmoid(double z);

extern template class DiagGaussian<float>;
extern template class DiagGaussian<double>;
extern template class Dirichlet<float>;
extern template class Dirichlet<double>;

}  // namespace uavmec::nn
