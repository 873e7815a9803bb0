// AVX2 + FMA copies of the KLT encoder's large products and its reduction to
// a tridiagonal matrix (klt_products.h).
// This file alone is compiled with -mavx2 -mfma (src/meshseq/codec/
// CMakeLists.txt). Eigen's templates instantiated here are in a namespace of
// their own, so the linker cannot merge them with the baseline copies the
// rest of the library instantiates (the same names otherwise: one of the two
// would serve both). Nothing but Eigen and these functions is defined here:
// the test klt_avx2_object_symbols (check_avx2_symbols.sh) reads the object
// file's symbols and fails on any other global or weak one.
#define Eigen meshseq_eigen_avx2
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#undef Eigen

#include "meshseq/codec/klt_products.h"

namespace meshseq::codec {

void rank_update_lower_avx2(const double* y, ptrdiff_t rows, ptrdiff_t cols, double* out) {
  using M = meshseq_eigen_avx2::Matrix<double, meshseq_eigen_avx2::Dynamic, meshseq_eigen_avx2::Dynamic>;
  meshseq_eigen_avx2::Map<const M> ym(y, rows, cols);
  meshseq_eigen_avx2::Map<M> o(out, rows, rows);
  o.selfadjointView<meshseq_eigen_avx2::Lower>().rankUpdate(ym);
}

void transposed_product_avx2(const double* b, ptrdiff_t rows, ptrdiff_t k, const double* y, ptrdiff_t cols, double* out,
                             ptrdiff_t ld_out) {
  using M = meshseq_eigen_avx2::Matrix<double, meshseq_eigen_avx2::Dynamic, meshseq_eigen_avx2::Dynamic>;
  meshseq_eigen_avx2::Map<const M> bm(b, rows, k);
  meshseq_eigen_avx2::Map<const M> ym(y, rows, cols);
  meshseq_eigen_avx2::Map<M, 0, meshseq_eigen_avx2::OuterStride<>> o(out, k, cols,
                                                                     meshseq_eigen_avx2::OuterStride<>(ld_out));
  o.noalias() = bm.transpose() * ym;
}

void tridiagonalize_avx2(double* a, ptrdiff_t n, double* h, double* diagonal, double* sub) {
  using M = meshseq_eigen_avx2::Matrix<double, meshseq_eigen_avx2::Dynamic, meshseq_eigen_avx2::Dynamic>;
  using V = meshseq_eigen_avx2::Matrix<double, meshseq_eigen_avx2::Dynamic, 1>;
  // On a copy aligned for AVX (32 bytes, this file's Eigen allocates so): the
  // reduction's matrix-vector products go straight through the matrix, and
  // their vector loops start at its first aligned element, so their
  // roundings would depend on where malloc put `a` (16-byte aligned), and two
  // encodes of the same input could differ.
  M work = meshseq_eigen_avx2::Map<const M>(a, n, n);
  V coefficients(n - 1);
  meshseq_eigen_avx2::internal::tridiagonalization_inplace(work, coefficients);
  meshseq_eigen_avx2::Map<M>(a, n, n) = work;
  meshseq_eigen_avx2::Map<V>(h, n - 1) = coefficients;
  meshseq_eigen_avx2::Map<V>(diagonal, n) = work.diagonal();
  meshseq_eigen_avx2::Map<V>(sub, n - 1) = work.template diagonal<-1>();
}

}  // namespace meshseq::codec
