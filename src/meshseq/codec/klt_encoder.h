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
#include <memory>
#include <span>
#include <vector>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/trajectory_klt.h"
#include "meshseq/core/huge_pages.h"

namespace meshseq::codec {

// A window's trajectories Y (3n x V, column-major doubles, exactly the
// frames' floats): Y(a n + t, v) = frame t, vertex v, axis a. The encoder's
// one copy of the window's frames.
struct Trajectories {
  uint32_t n = 0, vertices = 0;
  HugeBuffer<double> values;  // written in full (set_frames()) before it is read

  // Sized for n frames (keeps the capacity of a longer window).
  void resize(uint32_t frames, uint32_t vertex_count);
  // Frames [first, first + count) from or into `xyz` (count x 3V floats,
  // frame-major).
  void set_frames(uint32_t first, uint32_t count, std::span<const float> xyz);
  void get_frames(uint32_t first, uint32_t count, std::span<float> xyz) const;
};

struct WindowReduction;  // klt_encoder.cpp

// The eigenvectors of Y Y^T (not centred), by decreasing eigenvalue: every
// eigenvalue, and the leading `stored` vectors.
struct WindowAnalysis {
  uint32_t n = 0, vertices = 0, count = 0;
  std::vector<double> energy;   // the count eigenvalues (squared singular values)
  uint32_t stored = 0;          // vectors held (the first ones), at most count
  std::vector<double> vectors;  // 3n x stored, column-major
  // Where set, more vectors are found from it (find_vectors()).
  std::shared_ptr<WindowReduction> reduction;
};
// The components code_window() tries at `step` (the leading ones).
uint32_t candidate_count(const WindowAnalysis& analysis, double step);
// Holds the vectors of the candidates at `keep_step`; with 0, none yet but
// the covariance's reduction to a tridiagonal matrix, from which
// find_vectors() finds them as they are needed (the window of a file of one
// window, whose search may go anywhere: finding all its vectors cost more
// than the rest of its analysis). Deterministic: the same trajectories give
// the same analysis, on up to `threads` threads (0: one per core) or one.
WindowAnalysis analyse_window(const Trajectories& y, double keep_step, unsigned threads);
// Makes `analysis` hold at least `count` vectors (at most analysis.count),
// from its reduction; false where it holds fewer and has no reduction. The
// vectors are the same however many calls found them.
bool find_vectors(WindowAnalysis& analysis, uint32_t count);

// A window coded; `basis` and `coefficients` are what its frames are
// synthesized from (reconstruct_frames()).
struct CodedWindow {
  std::vector<uint8_t> chunk;  // the framed 'G' chunk
  uint32_t components = 0;
  uint64_t basis_bytes = 0, coefficient_bytes = 0;
  std::vector<float> basis;         // 3n x components, row-major, dequantized
  std::vector<float> coefficients;  // components x V, dequantized
};
// What code_window() keeps from one call to the next: the candidates'
// coefficients and B^T Y (candidates x V doubles each, its largest
// buffers), sized by the most candidates a window has had, so that trials
// and windows do not allocate them anew.
struct KltScratch {
  HugeBuffer<double> coefficients, products;  // each written in full before it is read
  HugeBuffer<float> rows;                     // the candidates' coefficients row by row
  // Room for `candidates` (more than that are allocated anew).
  void reserve(uint32_t candidates, uint32_t vertices);
};
// `analysis` holds at least candidate_count(analysis, step) vectors. On up
// to `threads` threads (0: one per core), the same bytes on any number.
CodedWindow code_window(const WindowAnalysis& analysis, const Trajectories& y, uint32_t index, uint32_t first_frame,
                        float step, const CodingGraph& graph, KltScratch& scratch, unsigned threads);
// Frames [first, first + count) of the window as the decoder has them, into
// `out` (count x 3V floats, frame-major), on up to `threads` threads.
void reconstruct_frames(const CodedWindow& coded, uint32_t n, uint32_t vertices, uint32_t first, uint32_t count,
                        float* out, unsigned threads);

}  // namespace meshseq::codec
