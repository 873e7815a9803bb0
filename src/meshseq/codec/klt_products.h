// The trajectory KLT encoder's two large dense products and its reduction to a
// tridiagonal matrix, with a second copy compiled for AVX2 + FMA
// (klt_products_avx2.cpp) taken at run time where the CPU has both. The encoder's bytes then depend on the CPU (fused
// multiply-adds round differently), as they already do on its cache sizes
// through Eigen's blocking; a decoder never sees the difference.
#pragma once

#include <cstddef>

namespace meshseq::codec {

// Whether the AVX2 + FMA copies run here (never with -DMESHSEQ_NO_CLONES, nor
// off x86-64).
bool klt_products_avx2();

// The lower triangle of out (rows x rows, column-major, zero on entry) +=
// Y Y^T, Y rows x cols column-major. AVX2 + FMA copy of Eigen's
// selfadjointView<Lower>().rankUpdate(Y).
void rank_update_lower_avx2(const double* y, ptrdiff_t rows, ptrdiff_t cols, double* out);

// out (k x cols, column-major, leading dimension ld_out) = B^T Y, B rows x k
// and Y rows x cols column-major. AVX2 + FMA copy of Eigen's product.
void transposed_product_avx2(const double* b, ptrdiff_t rows, ptrdiff_t k, const double* y, ptrdiff_t cols, double* out,
                             ptrdiff_t ld_out);

// Reduces the symmetric `a` (n x n, column-major, n >= 2; its lower triangle
// is read) to a tridiagonal T = Q^T A Q: T's diagonal into `diagonal` (n)
// and subdiagonal into `sub` (n - 1); `a` and `h` (n - 1) become Q's
// Householder reflectors in Eigen's packed form (Tridiagonalization's
// packedMatrix() and householderCoefficients()). AVX2 + FMA copy of Eigen's
// tridiagonalization_inplace.
void tridiagonalize_avx2(double* a, ptrdiff_t n, double* h, double* diagonal, double* sub);

}  // namespace meshseq::codec
