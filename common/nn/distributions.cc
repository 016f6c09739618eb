#include "nn/distributions.h"

#include <algorithm>
#include <boost/math/policies/policy.hpp>
#include <boost/math/special_functions/digamma.hpp>
#include <boost/math/special_functions/trigamma.hpp>
#include <cassert>
#include <cmath>
#include <stdexcept>

namespace uavmec::nn {
namespace {

constexpr double kHalfLog2Pi = 0.91893853320467274178;  // log(2 pi) / 2

// Full double precision without Boost's default promotion to long double, which is slower.
using SpecialPolicy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;

double Digamma(double x) { return boost::math::digamma(x, SpecialPolicy()); }
double Trigamma(double x) { return boost::math::trigamma(x, SpecialPolicy()); }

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

// One column's concentrations alpha_k = softplus(z_k) + 1e-3 and their derivatives sigmoid(z_k),
// sharing one exp per component; returns alpha_0. The special functions dominate the Dirichlet's
// cost, so each is evaluated once per component and call.
template <typename Scalar>
double ColumnConcentrations(const Scalar* z, Eigen::Index k, double* alpha, double* dalpha) {
  double alpha0 = 0.0;
  for (Eigen::Index j = 0; j < k; ++j) {
    const double zj = static_cast<double>(z[j]);
    const double e = std::exp(-std::abs(zj));
    // softplus(z) = max(z, 0) + log(1 + e^-|z|); sigmoid(z) = 1 / (1 + e^-z)
    alpha[j] = std::max(zj, 0.0) + std::log1p(e) + Dirichlet<Scalar>::kConcentrationOffset;
    if (dalpha != nullptr) dalpha[j] = zj >= 0.0 ? 1.0 / (1.0 + e) : e / (1.0 + e);
    alpha0 += alpha[j];
  }
  return alpha0;
}

void CheckComponents(Eigen::Index k) {
  if (k > kMaxDirichletComponents) {
    throw std::invalid_argument("Dirichlet: more components than kMaxDirichletComponents");
  }
}

}  // namespace

template <typename Scalar>
void Dirichlet<Scalar>::Concentrations(const ConstMatrixRef<Scalar>& z, Matrix* alpha) {
  CheckComponents(z.rows());
  double a[kMaxDirichletComponents];
  alpha->resize(z.rows(), z.cols());
  for (Eigen::Index i = 0; i < z.cols(); ++i) {
    ColumnConcentrations(z.col(i).data(), z.rows(), a, nullptr);
    for (Eigen::Index k = 0; k < z.rows(); ++k) (*alpha)(k, i) = static_cast<Scalar>(a[k]);
  }
}

template <typename Scalar>
void Dirichlet<Scalar>::Sample(const ConstMatrixRef<Scalar>& z, Rng& rng, Matrix* x) {
  const Eigen::Index kk = z.rows();
  CheckComponents(kk);
  x->resize(kk, z.cols());
  double alpha[kMaxDirichletComponents];
  double lg[kMaxDirichletComponents];
  for (Eigen::Index i = 0; i < z.cols(); ++i) {
    ColumnConcentrations(z.col(i).data(), kk, alpha, nullptr);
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
  double column_alpha[kMaxDirichletComponents];
  double column_dalpha[kMaxDirichletComponents];
  for (Eigen::Index i = 0; i < cols; ++i) {
    double* alpha = keep != nullptr ? &keep->alpha[kk * i] : column_alpha;
    double* dalpha = keep != nullptr ? &keep->dalpha[kk * i] : column_dalpha;
    const double alpha0 =
        ColumnConcentrations(z.col(i).data(), kk, alpha, keep != nullptr ? dalpha : nullptr);
    // log B(alpha) = sum_k lgamma(alpha_k) - lgamma(alpha_0), shared by both.
    // lgamma_r: std::lgamma writes the global signgam, a data race with per-UAV update threads.
    int sign = 0;
    double log_beta = -lgamma_r(alpha0, &sign);
    double log_term = 0.0;
    double psi_term = 0.0;
    for (Eigen::Index k = 0; k < kk; ++k) {
      log_beta += lgamma_r(alpha[k], &sign);
      if (logp != nullptr) {
        const double log_x = std::log(static_cast<double>(x(k, i)));
        if (keep != nullptr) keep->log_x[kk * i + k] = log_x;
        log_term += (alpha[k] - 1.0) * log_x;
      }
      if (entropy != nullptr) {
        const double psi = Digamma(alpha[k]);
        if (keep != nullptr) keep->psi[kk * i + k] = psi;
        psi_term += (alpha[k] - 1.0) * psi;
      }
    }
    // log p = -log B(alpha) + sum_k (alpha_k - 1) log x_k
    if (logp != nullptr) (*logp)(i) = static_cast<Scalar>(log_term - log_beta);
    // H = log B(alpha) + (alpha_0 - K) psi(alpha_0) - sum_k (alpha_k - 1) psi(alpha_k)
    if (entropy != nullptr) {
      const double psi0 = Digamma(alpha0);
      if (keep != nullptr) {
        keep->alpha0[i] = alpha0;
        keep->psi0[i] = psi0;
      }
      (*entropy)(i) = static_cast<Scalar>(log_beta + (alpha0 - double(kk)) * psi0 - psi_term);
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
  const Eigen::Index kk = z.rows();
  CheckComponents(kk);
  assert(w_logp == nullptr || (x.rows() == kk && x.cols() == z.cols()));
  assert(kept == nullptr || (kept->components == kk && kept->columns == z.cols()));
  dz->resize(kk, z.cols());
  double column_alpha[kMaxDirichletComponents];
  double column_dalpha[kMaxDirichletComponents];
  for (Eigen::Index i = 0; i < z.cols(); ++i) {
    const double* alpha = column_alpha;
    const double* dalpha = column_dalpha;
    double alpha0 = 0.0;
    if (kept != nullptr) {
      alpha = &kept->alpha[kk * i];
      dalpha = &kept->dalpha[kk * i];
      alpha0 = kept->alpha0[i];
    } else {
      alpha0 = ColumnConcentrations(z.col(i).data(), kk, column_alpha, column_dalpha);
    }
    const double wl = w_logp != nullptr ? static_cast<double>(w_logp[i * w_logp_stride]) : 0.0;
    const double we =
        w_entropy != nullptr ? static_cast<double>(w_entropy[i * w_entropy_stride]) : 0.0;
    double psi0 = 0.0;
    if (w_logp != nullptr) psi0 = kept != nullptr ? kept->psi0[i] : Digamma(alpha0);
    const double common = w_entropy != nullptr ? (alpha0 - double(kk)) * Trigamma(alpha0) : 0.0;
    for (Eigen::Index k = 0; k < kk; ++k) {
      double d = 0.0;
      // dlogp/dalpha_k = psi(alpha_0) - psi(alpha_k) + log x_k
      if (w_logp != nullptr) {
        const double psi = kept != nullptr ? kept->psi[kk * i + k] : Digamma(alpha[k]);
        const double log_x =
            kept != nullptr ? kept->log_x[kk * i + k] : std::log(static_cast<double>(x(k, i)));
        d += wl * (psi0 - psi + log_x);
      }
      // dH/dalpha_k = (alpha_0 - K) psi'(alpha_0) - (alpha_k - 1) psi'(alpha_k)
      if (w_entropy != nullptr) d += we * (common - (alpha[k] - 1.0) * Trigamma(alpha[k]));
      // dalpha_k/dz_k = sigmoid(z_k)
      (*dz)(k, i) = static_cast<Scalar>(d * dalpha[k]);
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
