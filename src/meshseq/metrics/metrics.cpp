#include "meshseq/metrics/metrics.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <vector>

namespace meshseq {

void ErrorAccumulator::add_frame(std::span<const float> reference, std::span<const float> test) {
  const size_t v = vertices_;
  assert(reference.size() == 3 * v && test.size() == 3 * v);
  if (v == 0) return;
  // E(G), column t: the mean of each coordinate over the frame's vertices.
  double mean[3] = {0.0, 0.0, 0.0};
  double lo[3], hi[3];
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::numeric_limits<double>::infinity();
    hi[c] = -std::numeric_limits<double>::infinity();
  }
  for (size_t i = 0; i < v; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double r = reference[3 * i + c];
      mean[c] += r;
      lo[c] = std::min(lo[c], r);
      hi[c] = std::max(hi[c], r);
    }
  }
  for (double& m : mean) m /= static_cast<double>(v);
  double spread = 0.0, error = 0.0, max_abs = max_abs_;
  for (size_t i = 0; i < v; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double r = reference[3 * i + c];
      const double d = r - mean[c];
      const double e = r - static_cast<double>(test[3 * i + c]);
      spread += d * d;
      error += e * e;
      max_abs = std::max(max_abs, std::fabs(e));
    }
  }
  spread_sq_ += spread;
  error_sq_ += error;
  max_abs_ = max_abs;
  if (frames_ == 0) {
    diagonal_ = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                          (hi[2] - lo[2]) * (hi[2] - lo[2]));
  }
  ++frames_;
}

ErrorMetrics ErrorAccumulator::result() const {
  ErrorMetrics m;
  m.frames = frames_;
  m.vertices = vertices_;
  m.max_abs_error = max_abs_;
  m.bbox_diagonal = diagonal_;
  const double inf = std::numeric_limits<double>::infinity();
  const double samples = static_cast<double>(frames_) * vertices_;
  m.rmse = samples > 0 ? std::sqrt(error_sq_ / samples) : 0.0;
  if (spread_sq_ > 0.0) {
    m.kg_error_percent = 100.0 * std::sqrt(error_sq_) / std::sqrt(spread_sq_);
  } else {
    m.kg_error_percent = error_sq_ == 0.0 ? 0.0 : inf;  // a still point: any error is infinite
  }
  m.psnr_db = m.rmse > 0.0 ? 20.0 * std::log10(diagonal_ / m.rmse) : inf;
  return m;
}

namespace {

StatusOr<ErrorMetrics> compare_unguarded(FrameSource& reference, FrameSource& test) {
  const SequenceInfo& a = reference.info();
  const SequenceInfo& b = test.info();
  if (a.frame_count != b.frame_count || a.vertex_count != b.vertex_count) {
    return InvalidArgument("the sequences differ in size: reference {} frames of {} vertices, test {} frames of {}",
                           a.frame_count, a.vertex_count, b.frame_count, b.vertex_count);
  }
  ErrorAccumulator acc(a.vertex_count);
  std::vector<float> r(a.floats_per_frame()), t(b.floats_per_frame());
  for (uint32_t k = 0; k < a.frame_count; ++k) {
    MESHSEQ_RETURN_IF_ERROR(reference.read_frame(k, r));
    MESHSEQ_RETURN_IF_ERROR(test.read_frame(k, t));
    acc.add_frame(r, t);
  }
  return acc.result();
}

}  // namespace

StatusOr<ErrorMetrics> compare_sequences(FrameSource& reference, FrameSource& test) {
  return no_throw("compare", [&] { return compare_unguarded(reference, test); });
}

}  // namespace meshseq
