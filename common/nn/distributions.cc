#include "nn/distributions.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

#include "nn/special_functions.h"

namespace uavmec::nn {
namespace {

constexpr double kHalfLog2Pi = 0.91893853320467274178;  // log(2 pi) / 2

}  // namespace

double Softplus(double z) {
  return z > 0.0 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z));
}

double Sigmoid(double z) {
  if (z >= 0.0) return 1.0 / (1.0 + std::exp(-z));
  const double e = std::exp(z);
  return e / (1.0 + e);
}

// ---------------------------------------------------------------------------------------------
// DiagGaussian

template <typename Scalar>
void DiagGaussian<Scalar>::Sample(const ConstMatrixRef<Scalar>& mean,
                                  const ConstVectorRef<Scalar>& log_std, Rng& rng, Matrix* action) {
  assert(log_std.size() == mean.rows());
  action->resize(mean.rows(), mean.cols());
  for (Eigen::Index i = 0; i < mean.cols(); ++i) {
    for (Eigen::Index d = 0; d < mean.rows(); ++d) {
      // a = mu + sigma eps
      (*action)(d, i) = mean(d, i) + std::exp(log_std(d)) * static_cast<Scalar>(rng.Normal());
    }
  }
}

template <typename Scalar>
void DiagGaussian<Scalar>::LogProb(const ConstMatrixRef<Scalar>& mean,
                                   const ConstVectorRef<Scalar>& log_std,
                                   const ConstMatrixRef<Scalar>& action, RowVector* logp) {
  assert(log_std.size() == mean.rows() && action.rows() == mean.rows() &&
         action.cols() == mean.cols());
  // logp = -|(a - mu) / sigma|^2 / 2 - sum log sigma - D log(2 pi) / 2
  const Scalar norm = -log_std.sum() - static_cast<Scalar>(kHalfLog2Pi) * Scalar(mean.rows());
  logp->setConstant(mean.cols(), norm);
  // Row by row, so 1 / sigma_d is one exp per dimension and no temporary is needed.
  for (Eigen::Index d = 0; d < mean.rows(); ++d) {
    const Scalar inv_std = std::exp(-log_std(d));
    logp->array() -= Scalar(0.5) * ((action.row(d) - mean.row(d)).array() * inv_std).square();
  }
}

template <typename Scalar>
Scalar DiagGaussian<Scalar>::Entropy(const ConstVectorRef<Scalar>& log_std) {
  // H = sum log sigma + D (1 + log 2 pi) / 2
  return log_std.sum() + Scalar(log_std.size()) * static_cast<Scalar>(0.5 + kHalfLog2Pi);
}

template <typename Scalar>
void DiagGaussian<Scalar>::LogProbGrad(const ConstMatrixRef<Scalar>& mean,
                                       const ConstVectorRef<Scalar>& log_std,
                                       const ConstMatrixRef<Scalar>& action,
                                       const ConstRowVectorRef<Scalar>& w, Matrix* dmean,
                                       Vector* dlog_std) {
  assert(w.size() == mean.cols() && action.rows() == mean.rows() && action.cols() == mean.cols());
  dmean->resize(mean.rows(), mean.cols());
  dlog_std->resize(mean.rows());
  for (Eigen::Index d = 0; d < mean.rows(); ++d) {
    const Scalar inv_std = std::exp(-log_std(d));
    // r = (a - mu) / sigma, the standardised residual, held in dmean's row for now.
    auto r = dmean->row(d);
    r = (action.row(d) - mean.row(d)) * inv_std;
    // dlog_std_d = sum_i w_i (r_i^2 - 1)
    (*dlog_std)(d) = ((r.array().square() - Scalar(1)) * w.array()).sum();
    // dmean_d = w (a - mu) / sigma^2 = w r / sigma
    r.array() *= w.array() * inv_std;
  }
}

template <typename Scalar>
void DiagGaussian<Scalar>::EntropyGrad(const ConstVectorRef<Scalar>& log_std, Scalar w,
                                       Vector* dlog_std) {
  dlog_std->setConstant(log_std.size(), w);
}

// ---------------------------------------------------------------------------------------------
// Dirichlet

namespace {

// Components evaluated per pass of the special functions: a multiple of their lane width, and
// small enough for the stack.
constexpr Eigen::Index kChunk = 512;
static_assert(kChunk % special::kLane == 0 && kChunk >= kMaxDirichletComponents);

void CheckComponents(Eigen::Index k) {
  if (k > kMaxDirichletComponents) {
    throw std::invalid_argument("Dirichlet: more components than kMaxDirichletComponents");
  }
}

// Columns [first, first + count) of a K x B matrix, copied to a contiguous K x count block in
// double.
template <typename Scalar>
void GatherColumns(const ConstMatrixRef<Scalar>& m, Eigen::Index first, Eigen::Index count,
                   double* out) {
  const Eigen::Index kk = m.rows();
  for (Eigen::Index i = 0; i < count; ++i) {
    for (Eigen::Index k = 0; k < kk; ++k) out[kk * i + k] = static_cast<double>(m(k, first + i));
  }
}

// Concentrations alpha = softplus(z) + 1e-3 of `count` columns and their derivatives sigmoid(z)
// (dalpha may be null), with alpha_0 per column.
template <typename Scalar>
void ChunkConcentrations(const ConstMatrixRef<Scalar>& z, Eigen::Index first, Eigen::Index count,
                         double* alpha, double* dalpha, double* alpha0) {
  const Eigen::Index kk = z.rows();
  GatherColumns(z, first, count, alpha);
  special::SoftplusSigmoid(alpha, kk * count, Dirichlet<Scalar>::kConcentrationOffset, alpha,
                           dalpha);
  for (Eigen::Index i = 0; i < count; ++i) {
    double sum = 0.0;
    for (Eigen::Index k = 0; k < kk; ++k) sum += alpha[kk * i + k];
    alpha0[i] = sum;
  }
}

}  // namespace

template <typename Scalar>
void Dirichlet<Scalar>::Concentrations(const ConstMatrixRef<Scalar>& z, Matrix* alpha) {
  const Eigen::Index kk = z.rows();
  CheckComponents(kk);
  alpha->resize(kk, z.cols());
  double a[kChunk], a0[kChunk];
  const Eigen::Index per = kChunk / std::max<Eigen::Index>(kk, 1);
  for (Eigen::Index c = 0; c < z.cols(); c += per) {
    const Eigen::Index n = std::min(per, z.cols() - c);
    ChunkConcentrations(z, c, n, a, nullptr, a0);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index k = 0; k < kk; ++k) (*alpha)(k, c + i) = static_cast<Scalar>(a[kk * i + k]);
    }
  }
}

template <typename Scalar>
void Dirichlet<Scalar>::Sample(const ConstMatrixRef<Scalar>& z, Rng& rng, Matrix* x) {
  const Eigen::Index kk = z.rows();
  CheckComponents(kk);
  x->resize(kk, z.cols());
  double alpha[kMaxDirichletComponents];
  double lg[kMaxDirichletComponents];
  double alpha0 = 0.0;
  for (Eigen::Index i = 0; i < z.cols(); ++i) {
    ChunkConcentrations(z, i, 1, alpha, nullptr, &alpha0);
    double top = -HUGE_VAL;
    for (Eigen::Index k = 0; k < kk; ++k) {
      // G ~ Gamma(alpha): for alpha < 1, G = G' U^(1/alpha) with G' ~ Gamma(alpha + 1), drawn in
      // the order Rng::Gamma draws them but kept as a logarithm, since U^(1/alpha) underflows.
      if (alpha[k] < 1.0) {
        const double u = rng.Uniform();
        const double g1 = rng.Gamma(alpha[k] + 1.0);
        lg[k] = std::log(g1) + std::log(u > 0.0 ? u : 0x1.0p-53) / alpha[k];
      } else {
        lg[k] = std::log(rng.Gamma(alpha[k]));
      }
      top = std::max(top, lg[k]);
    }
    // x_k = G_k / sum_j G_j, computed as a softmax of the log variates.
    double sum = 0.0;
    for (Eigen::Index k = 0; k < kk; ++k) {
      lg[k] = std::exp(lg[k] - top);
      sum += lg[k];
    }
    // Clamp to >= 1e-6 and renormalise (docs/model.md section 7).
    double clamped_sum = 0.0;
    for (Eigen::Index k = 0; k < kk; ++k) {
      lg[k] = std::max(lg[k] / sum, kComponentFloor);
      clamped_sum += lg[k];
    }
    for (Eigen::Index k = 0; k < kk; ++k) {
      (*x)(k, i) = static_cast<Scalar>(lg[k] / clamped_sum);
    }
  }
}

template <typename Scalar>
void Dirichlet<Scalar>::Mean(const ConstMatrixRef<Scalar>& z, Matrix* mean) {
  Concentrations(z, mean);
  // E[x] = alpha / alpha_0
  mean->array().rowwise() /= mean->array().colwise().sum();
}

template <typename Scalar>
void Dirichlet<Scalar>::LogProbEntropy(const ConstMatrixRef<Scalar>& z,
                                       const ConstMatrixRef<Scalar>& x, RowVector* logp,
                                       RowVector* entropy, DirichletTerms* keep) {
  const Eigen::Index kk = z.rows(), cols = z.cols();
  CheckComponents(kk);
  assert(logp == nullptr || (x.rows() == kk && x.cols() == cols));
  assert(keep == nullptr || (logp != nullptr && entropy != nullptr));
  if (logp != nullptr) logp->resize(cols);
  if (entropy != nullptr) entropy->resize(cols);
  if (keep != nullptr) {
    keep->components = kk;
    keep->columns = cols;
    for (auto* v : {&keep->alpha, &keep->dalpha, &keep->psi, &keep->log_x}) v->resize(kk * cols);
    keep->alpha0.resize(cols);
    keep->psi0.resize(cols);
  }
  double alpha[kChunk], dalpha[kChunk], log_gamma[kChunk], psi[kChunk], log_x[kChunk];
  double alpha0[kChunk], log_gamma0[kChunk], psi0[kChunk];
  const Eigen::Index per = kChunk / std::max<Eigen::Index>(kk, 1);
  for (Eigen::Index c = 0; c < cols; c += per) {
    const Eigen::Index n = std::min(per, cols - c), m = kk * n;
    ChunkConcentrations(z, c, n, alpha, keep != nullptr ? dalpha : nullptr, alpha0);
    special::LogGamma(alpha, m, log_gamma);
    special::LogGamma(alpha0, n, log_gamma0);
    if (logp != nullptr) {
      GatherColumns(x, c, n, log_x);
      special::Log(log_x, m, log_x);
    }
    if (entropy != nullptr) {
      special::Digamma(alpha, m, psi);
      special::Digamma(alpha0, n, psi0);
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      // log B(alpha) = sum_k lgamma(alpha_k) - lgamma(alpha_0), shared by both.
      double log_beta = -log_gamma0[i];
      double log_term = 0.0;
      double psi_term = 0.0;
      for (Eigen::Index k = 0; k < kk; ++k) {
        const Eigen::Index j = kk * i + k;
        log_beta += log_gamma[j];
        if (logp != nullptr) log_term += (alpha[j] - 1.0) * log_x[j];
        if (entropy != nullptr) psi_term += (alpha[j] - 1.0) * psi[j];
      }
      // log p = -log B(alpha) + sum_k (alpha_k - 1) log x_k
      if (logp != nullptr) (*logp)(c + i) = static_cast<Scalar>(log_term - log_beta);
      // H = log B(alpha) + (alpha_0 - K) psi(alpha_0) - sum_k (alpha_k - 1) psi(alpha_k)
      if (entropy != nullptr) {
        (*entropy)(c + i) =
            static_cast<Scalar>(log_beta + (alpha0[i] - double(kk)) * psi0[i] - psi_term);
      }
    }
    if (keep != nullptr) {
      const Eigen::Index at = kk * c;
      std::copy_n(alpha, m, &keep->alpha[at]);
      std::copy_n(dalpha, m, &keep->dalpha[at]);
      std::copy_n(psi, m, &keep->psi[at]);
      std::copy_n(log_x, m, &keep->log_x[at]);
      std::copy_n(alpha0, n, &keep->alpha0[c]);
      std::copy_n(psi0, n, &keep->psi0[c]);
    }
  }
}

template <typename Scalar>
void Dirichlet<Scalar>::LogProb(const ConstMatrixRef<Scalar>& z, const ConstMatrixRef<Scalar>& x,
                                RowVector* logp) {
  LogProbEntropy(z, x, logp, nullptr);
}

template <typename Scalar>
void Dirichlet<Scalar>::Entropy(const ConstMatrixRef<Scalar>& z, RowVector* entropy) {
  LogProbEntropy(z, z, nullptr, entropy);
}

template <typename Scalar>
void Dirichlet<Scalar>::Gradient(const ConstMatrixRef<Scalar>& z, const ConstMatrixRef<Scalar>& x,
                                 const Scalar* w_logp, const Scalar* w_entropy,
                                 Eigen::Index w_logp_stride, Eigen::Index w_entropy_stride,
                                 Matrix* dz, const DirichletTerms* kept) {
  const Eigen::Index kk = z.rows(), cols = z.cols();
  CheckComponents(kk);
  assert(w_logp == nullptr || (x.rows() == kk && x.cols() == cols));
  assert(kept == nullptr || (kept->components == kk && kept->columns == cols));
  dz->resize(kk, cols);
  // Without kept terms they are computed here, chunk by chunk, into these.
  double own_alpha[kChunk], own_dalpha[kChunk], own_psi[kChunk], own_log_x[kChunk];
  double own_alpha0[kChunk], own_psi0[kChunk];
  double trigamma[kChunk], trigamma0[kChunk];
  const Eigen::Index per = kChunk / std::max<Eigen::Index>(kk, 1);
  for (Eigen::Index c = 0; c < cols; c += per) {
    const Eigen::Index n = std::min(per, cols - c), m = kk * n;
    const double *alpha = own_alpha, *dalpha = own_dalpha, *psi = own_psi, *log_x = own_log_x;
    const double *alpha0 = own_alpha0, *psi0 = own_psi0;
    if (kept != nullptr) {
      alpha = &kept->alpha[kk * c];
      dalpha = &kept->dalpha[kk * c];
      psi = &kept->psi[kk * c];
      log_x = &kept->log_x[kk * c];
      alpha0 = &kept->alpha0[c];
      psi0 = &kept->psi0[c];
    } else {
      ChunkConcentrations(z, c, n, own_alpha, own_dalpha, own_alpha0);
      if (w_logp != nullptr) {
        special::Digamma(own_alpha, m, own_psi);
        special::Digamma(own_alpha0, n, own_psi0);
        GatherColumns(x, c, n, own_log_x);
        special::Log(own_log_x, m, own_log_x);
      }
    }
    if (w_entropy != nullptr) {
      special::Trigamma(alpha, m, trigamma);
      special::Trigamma(alpha0, n, trigamma0);
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index col = c + i;
      const double wl = w_logp != nullptr ? static_cast<double>(w_logp[col * w_logp_stride]) : 0.0;
      const double we =
          w_entropy != nullptr ? static_cast<double>(w_entropy[col * w_entropy_stride]) : 0.0;
      const double common = w_entropy != nullptr ? (alpha0[i] - double(kk)) * trigamma0[i] : 0.0;
      for (Eigen::Index k = 0; k < kk; ++k) {
        const Eigen::Index j = kk * i + k;
        double d = 0.0;
        // dlogp/dalpha_k = psi(alpha_0) - psi(alpha_k) + log x_k
        if (w_logp != nullptr) d += wl * (psi0[i] - psi[j] + log_x[j]);
        // dH/dalpha_k = (alpha_0 - K) psi'(alpha_0) - (alpha_k - 1) psi'(alpha_k)
        if (w_entropy != nullptr) d += we * (common - (alpha[j] - 1.0) * trigamma[j]);
        // dalpha_k/dz_k = sigmoid(z_k)
        (*dz)(k, col) = static_cast<Scalar>(d * dalpha[j]);
      }
    }
  }
}

template <typename Scalar>
void Dirichlet<Scalar>::LogProbGrad(const ConstMatrixRef<Scalar>& z,
                                    const ConstMatrixRef<Scalar>& x,
                                    const ConstRowVectorRef<Scalar>& w, Matrix* dz) {
  assert(w.size() == z.cols());
  Gradient(z, x, w.data(), nullptr, w.innerStride(), 0, dz);
}

template <typename Scalar>
void Dirichlet<Scalar>::EntropyGrad(const ConstMatrixRef<Scalar>& z,
                                    const ConstRowVectorRef<Scalar>& w, Matrix* dz) {
  assert(w.size() == z.cols());
  Gradient(z, z, nullptr, w.data(), 0, w.innerStride(), dz);
}

template <typename Scalar>
void Dirichlet<Scalar>::LogProbEntropyGrad(const ConstMatrixRef<Scalar>& z,
                                           const ConstMatrixRef<Scalar>& x,
                                           const ConstRowVectorRef<Scalar>& w_logp,
                                           const ConstRowVectorRef<Scalar>& w_entropy, Matrix* dz,
                                           const DirichletTerms* kept) {
  assert(w_logp.size() == z.cols() && w_entropy.size() == z.cols());
  Gradient(z, x, w_logp.data(), w_entropy.data(), w_logp.innerStride(), w_entropy.innerStride(), dz,
           kept);
}

template class DiagGaussian<float>;
template class DiagGaussian<double>;
template class Dirichlet<float>;
template class Dirichlet<double>;

}  // namespace uavmec::nn
