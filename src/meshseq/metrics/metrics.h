// Error metrics between a reference sequence G and a test sequence G' (the
// KG error is the paper's, section 5), accumulated frame by frame so that no
// sequence needs to be in memory:
//   kg_error_percent = 100 ||G - G'||_F / ||G - E(G)||_F, E(G) holding in
//                      column t the per-frame mean of each coordinate of G;
//   rmse             = sqrt(sum over vertices and frames of |p - p'|^2 / (V F)),
//                      the root mean square Euclidean vertex error;
//   max_abs_error    = the largest |coordinate difference|;
//   psnr_db          = 20 log10(d / rmse), d the bounding-box diagonal of the
//                      first reference frame.
#pragma once

#include <cstdint>
#include <span>

#include "meshseq/core/sequence.h"

namespace meshseq {

struct ErrorMetrics {
  uint32_t frames = 0;
  uint32_t vertices = 0;
  double kg_error_percent = 0.0;
  double rmse = 0.0;
  double max_abs_error = 0.0;
  double psnr_db = 0.0;  // +infinity for identical sequences
  double bbox_diagonal = 0.0;
};

class ErrorAccumulator {
 public:
  explicit ErrorAccumulator(uint32_t vertex_count) : vertices_(vertex_count) {}
  // Adds one frame of reference and test positions (3 * V floats each).
  void add_frame(std::span<const float> reference, std::span<const float> test);
  ErrorMetrics result() const;

 private:
  uint32_t vertices_;
  uint32_t frames_ = 0;
  double error_sq_ = 0.0;   // ||G - G'||^2
  double spread_sq_ = 0.0;  // ||G - E(G)||^2
  double max_abs_ = 0.0;
  double diagonal_ = 0.0;
};

// Compares two sources frame by frame; InvalidArgument if their frame or
// vertex counts differ.
StatusOr<ErrorMetrics> compare_sequences(FrameSource& reference, FrameSource& test);

}  // namespace meshseq
