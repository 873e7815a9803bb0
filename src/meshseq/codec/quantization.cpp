#include "meshseq/codec/quantization.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace meshseq::codec {

int value_shift(const FileHeader& header) { return header.profile == Profile::kPaper ? 0 : kFractionBits; }

void dequantize_frame(const int32_t* q, size_t stride, const std::array<float, 3>& step, int shift, float* out) {
  for (size_t i = 0; i < stride; i += 3) {
    for (size_t a = 0; a < 3; ++a) out[i + a] = dequantize(q[i + a], step[a], shift);
  }
}

void quantize_frame(std::span<const float> values, const std::array<float, 3>& step, int32_t* q) {
  for (size_t i = 0; i < values.size(); i += 3) {
    for (size_t a = 0; a < 3; ++a) {
      const double k = std::nearbyint(static_cast<double>(values[i + a]) / static_cast<double>(step[a]));
      q[i + a] =
          static_cast<int32_t>(std::clamp(k, -static_cast<double>(kMaxQuantized), static_cast<double>(kMaxQuantized)));
    }
  }
}

std::vector<int32_t> to_fixed_point(std::span<const float> frame, const std::array<float, 3>& step) {
  std::vector<int32_t> r(frame.size());
  for (size_t i = 0; i < r.size(); ++i) {
    const double k = std::nearbyint(static_cast<double>(frame[i]) * kFractionOne / static_cast<double>(step[i % 3]));
    r[i] = static_cast<int32_t>(
        std::clamp(k, -static_cast<double>(kMaxSpatialValue), static_cast<double>(kMaxSpatialValue)));
  }
  return r;
}

// A value beyond the decoder's range would be clamped, silently wrong; the
// bound only binds for degenerate input (a first frame of one point, a mesh
// far from the origin for its size) or --quality near its maximum. The factor
// 2: LF differences of the paper profile span twice the values, DPCM rounds
// around predictions.
void bound_step(float& step, std::span<const float* const> frames, size_t stride, size_t axis, Profile profile) {
  const double range =
      profile == Profile::kPaper ? kMaxQuantized / 2.0 : static_cast<double>(kMaxSpatialValue / kFractionOne) / 2.0;
  double peak = 0.0;
  for (const float* f : frames) {
    for (size_t i = axis; i < stride; i += 3) peak = std::max(peak, std::fabs(double{f[i]}));
  }
  const double lo = peak / range;
  double s = step;
  if (!(s >= lo)) s = lo;
  if (!(s <= std::numeric_limits<float>::max())) s = std::max(2.0 * peak, lo);
  // The decoder's largest step (the subband is all zeros long before).
  s = std::min(s, double{kMaxStep});
  step = s > 0.0 ? static_cast<float>(s) : 1.0f;
  if (static_cast<double>(step) < lo) step = std::nextafter(step, std::numeric_limits<float>::infinity());
}

}  // namespace meshseq::codec
