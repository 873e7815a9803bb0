// The encoder's side of the trajectory KLT (trajectory_klt.h): the
// principal components of a window's trajectories, and the coding of the
// window at a step q, with the components chosen by rate-distortion cost.
//
// At step q (the coefficients' one step; with an orthonormal basis equal
// steps are equal slopes) component k's basis vector is quantized with the
// step q / s_k (s_k its singular value: the error its entries cause is s_k^2
// times theirs), the coefficients are the least-squares fit of the window to
// the quantized basis, and a component is kept when the squared error its
// removal adds exceeds lambda times its bits (basis and coefficients costed
// alone), lambda = q^2 ln 2 / 6 as for a uniform quantizer at high rate.
// Components with coefficients of rms below q / 5 are not tried.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/trajectory_klt.h"

namespace meshseq::codec {

// The eigenvectors of Y Y^T, Y the window's 3n x V trajectories (not
// centred), by decreasing eigenvalue.
struct WindowAnalysis {
  uint32_t n = 0, vertices = 0, count = 0;
  std::vector<double> vectors;  // 3n x count, column-major
  std::vector<double> energy;   // eigenvalues (squared singular values)
};
// `frames`: n x 3V floats, frame-major.
WindowAnalysis analyse_window(std::span<const float> frames, uint32_t n, uint32_t vertices);

struct CodedWindow {
  std::vector<uint8_t> chunk;  // the framed 'G' chunk
  std::vector<float> recon;    // n x 3V, exactly the decoder's frames
  uint32_t components = 0;
  uint64_t basis_bytes = 0, coefficient_bytes = 0;
};
CodedWindow code_window(const WindowAnalysis& analysis, std::span<const float> frames, uint32_t index,
                        uint32_t first_frame, float step, const CodingGraph& graph, unsigned threads);

}  // namespace meshseq::codec
