// Principal components of a block of trajectories: the truncated singular
// value decomposition of Alexa and Mueller, "Representing animations by
// principal components" (Eurographics 2000).
//
// A block is `rows` trajectories of `cols` samples each, stored column after
// column: sample t of trajectory i at data[t * rows + i]. For an animation
// with rows = 3V and cols = F this is the layout of Sequence::positions
// (column t is frame t, trajectory i one coordinate of one vertex); the glTF
// basis coder (gltf_basis.h) uses it that way, so u_j are morph targets and
// s_j v_j(t) their weights. The same call on a group of frames gives the
// temporal basis v_j of an adaptive transform (the other direction).
//
// With `center`, each trajectory's mean over its samples is removed first;
// the centred block A (rows x cols) is factored A = sum_j s_j u_j v_j^T with
// orthonormal u_j (length rows) and v_j (length cols), s_0 >= s_1 >= ... > 0.
//
// Computed in double through the eigendecomposition of the smaller of the
// Gram matrix A^T A (cols x cols) and the covariance A A^T (rows x rows):
// O(rows cols min(rows, cols)) operations, rows x cols doubles of memory.
// Singular values come out of the square roots of eigenvalues (accurate to
// about 1e-8 s_0), and the other side's vectors out of a division by them:
// components far below s_0 (1e-4 of it and less) lose orthogonality, and
// those below `relative_floor` x s_0 are dropped as numerically zero. The
// glTF basis uses components down to about the error asked (1e-3 s_0 for a
// KG error of 0.1 %).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace meshseq::basis {

struct TruncatedBasis {
  size_t rows = 0;
  size_t cols = 0;
  std::vector<double> mean;      // rows: the means removed (zeros without centring)
  std::vector<double> singular;  // k singular values, non-increasing, positive
  std::vector<double> u;         // k x rows: u[j * rows + i]
  std::vector<double> v;         // k x cols: v[j * cols + t]
  double energy = 0.0;           // ||A||_F^2: energy left out = energy - sum s_j^2

  size_t components() const { return singular.size(); }
  const double* u_row(size_t j) const { return u.data() + j * rows; }
  const double* v_row(size_t j) const { return v.data() + j * cols; }
  // s_j v_j(t) = u_j . (column t - mean): trajectory t's coordinate on u_j.
  double coefficient(size_t j, size_t t) const { return singular[j] * v[j * cols + t]; }
};

// The leading min(max_components, rows, cols) components of `data`
// (rows x cols, column-major as above).
TruncatedBasis truncated_basis(std::span<const float> data, size_t rows, size_t cols, size_t max_components,
                               bool center = true, double relative_floor = 1e-7);

}  // namespace meshseq::basis
