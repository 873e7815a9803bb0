// The paper's "PCA" baseline: Alexa and Mueller, "Representing animations by
// principal components" (Eurographics 2000).
//
// The 3V x F trajectory matrix A (column t = frame t, the mean shape over
// time removed from every vertex coordinate) is factored A = U S V^T; the
// file keeps k components: the mean shape m, the basis vectors u_j and the
// coefficients c_j(t) = s_j v_j(t), so frame t = m + sum_j u_j c_j(t).
//
// Every bit a decoder needs is in the file: header, the connectivity (once),
// s_j (float32, they set the basis steps), and the quantized mean, basis and
// coefficients, range coded with adaptive contexts. One step parameter
// `delta` (position units) drives the quantizers, chosen so that every
// quantized value adds the same squared error to the reconstruction
// (high-rate optimal allocation): coefficients step delta, u_j step
// delta / s_j (an error e in u_j costs s_j^2 e^2), mean step
// delta / sqrt(F) (it is added to every frame).
//
// The SVD is taken through the smaller Gram matrix (A^T A, F x F, for
// 3V >= F), in double: the k leading singular pairs are what is used.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "rd_common.h"

namespace meshseq::rd {

struct PcaOptions {
  int components = 16;
  // delta = bbox diagonal of frame 0 x 2^-bits.
  int bits = 10;
  std::string connectivity = "auto";
};

StatusOr<EncodeReport> pca_encode(const Sequence& sequence, const PcaOptions& options, std::vector<uint8_t>* file);
StatusOr<Sequence> pca_decode(std::span<const uint8_t> file, const std::string& name);

}  // namespace meshseq::rd
