#include "meshseq/basis/pca.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace meshseq::basis {

TruncatedBasis truncated_basis(std::span<const float> data, size_t rows, size_t cols, size_t max_components,
                               bool center, double relative_floor) {
  TruncatedBasis b;
  b.rows = rows;
  b.cols = cols;
  b.mean.assign(rows, 0.0);
  if (rows == 0 || cols == 0 || data.size() < rows * cols) return b;
  const auto r = static_cast<Eigen::Index>(rows), c = static_cast<Eigen::Index>(cols);
  Eigen::MatrixXd a = Eigen::Map<const Eigen::MatrixXf>(data.data(), r, c).cast<double>();
  if (center) {
    const Eigen::VectorXd mean = a.rowwise().mean();
    a.colwise() -= mean;
    for (size_t i = 0; i < rows; ++i) b.mean[i] = mean(static_cast<Eigen::Index>(i));
  }
  b.energy = a.squaredNorm();
  if (!(b.energy > 0.0)) return b;

  // Eigenpairs of the smaller symmetric product, largest first.
  const bool gram = c <= r;
  const Eigen::Index n = gram ? c : r;
  Eigen::MatrixXd product = Eigen::MatrixXd::Zero(n, n);
  if (gram) {
    product.selfadjointView<Eigen::Lower>().rankUpdate(a.transpose());
  } else {
    product.selfadjointView<Eigen::Lower>().rankUpdate(a);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(product);
  const Eigen::VectorXd lambda = eig.eigenvalues().reverse();
  const Eigen::MatrixXd vectors = eig.eigenvectors().rowwise().reverse();

  const double s0 = std::sqrt(std::max(lambda(0), 0.0));
  const size_t k_max = std::min({max_components, rows, cols});
  size_t k = 0;
  while (k < k_max && std::sqrt(std::max(lambda(static_cast<Eigen::Index>(k)), 0.0)) > relative_floor * s0) ++k;
  b.singular.resize(k);
  b.u.resize(k * rows);
  b.v.resize(k * cols);
  for (size_t j = 0; j < k; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    const double s = std::sqrt(lambda(jj));
    b.singular[j] = s;
    // The other side's vector: u = A v / s, or v = A^T u / s.
    Eigen::VectorXd uj, vj;
    if (gram) {
      vj = vectors.col(jj);
      uj = a * vj / s;
    } else {
      uj = vectors.col(jj);
      vj = a.transpose() * uj / s;
    }
    // A deterministic sign: the largest entry of u_j is positive.
    Eigen::Index at = 0;
    uj.cwiseAbs().maxCoeff(&at);
    const double sign = uj(at) < 0.0 ? -1.0 : 1.0;
    for (size_t i = 0; i < rows; ++i) b.u[j * rows + i] = sign * uj(static_cast<Eigen::Index>(i));
    for (size_t t = 0; t < cols; ++t) b.v[j * cols + t] = sign * vj(static_cast<Eigen::Index>(t));
  }
  return b;
}

}  // namespace meshseq::basis
