#include "nn/init.h"

#include <Eigen/QR>
#include <algorithm>

namespace uavmec::nn {

template <typename Scalar>
void OrthogonalInit(Eigen::Ref<MatrixX<Scalar>> w, double gain, Rng& rng) {
  const Eigen::Index rows = w.rows();
  const Eigen::Index cols = w.cols();
  if (rows == 0 || cols == 0) return;
  // torch draws the Gaussian in W's shape and factors its transpose when W is wide, so that the
  // factored matrix is always tall (m >= n).
  Eigen::MatrixXd flat(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) flat(i, j) = rng.Normal();
  }
  const bool wide = rows < cols;
  const Eigen::MatrixXd a = wide ? Eigen::MatrixXd(flat.transpose()) : flat;
  const Eigen::Index m = a.rows();
  const Eigen::Index n = a.cols();
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(m, n);
  // Q diag(sign(R_jj)) makes the factorisation unique, so Q is Haar-distributed.
  for (Eigen::Index j = 0; j < n; ++j) {
    if (qr.matrixQR()(j, j) < 0.0) q.col(j) *= -1.0;
  }
  if (wide) {
    w = (gain * q.transpose()).template cast<Scalar>();
  } else {
    w = (gain * q).template cast<Scalar>();
  }
}

template void OrthogonalInit<float>(Eigen::Ref<MatrixX<float>>, double, Rng&);
template void OrthogonalInit<double>(Eigen::Ref<MatrixX<double>>, double, Rng&);

}  // namespace uavmec::nn
