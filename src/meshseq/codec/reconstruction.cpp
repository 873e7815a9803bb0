#include "meshseq/codec/reconstruction.h"

#include <algorithm>

#include "meshseq/codec/compensation.h"
#include "meshseq/codec/lifting.h"
#include "meshseq/codec/quantization.h"

namespace meshseq::codec {

void reconstruct_gof(const GofLayout& layout, const GofPayload& gof, int shift, std::span<const uint8_t> labels,
                     std::span<const float> first_frame, std::span<float> out) {
  const size_t stride = out.size() / (size_t{layout.frames} + 1);
  auto dequantize_at = [&](uint32_t t, const std::array<float, 3>& step) {
    dequantize_frame(gof.q.data() + size_t{t} * stride, stride, step, shift, out.data() + size_t{t} * stride);
  };
  for (uint32_t t : layout.lf) {
    if (t == 0 && !first_frame.empty()) {
      std::copy(first_frame.begin(), first_frame.end(), out.begin());
    } else {
      dequantize_at(t, gof.steps.lf);
    }
  }
  for (size_t j = 0; j < layout.hf.size(); ++j) {
    for (const HfFrame& f : layout.hf[j]) dequantize_at(f.t, gof.steps.hf[j]);
  }
  if (layout.has_lookahead) {
    // The look-ahead is coded uncompensated; the transform needs it
    // compensated like the GOF.
    dequantize_at(layout.frames, gof.steps.lf);
    apply_displacements(out, stride, labels, gof.displacements, -1, layout.frames, 1);
  }
  inverse_lifting(out, stride, layout);
  apply_displacements(out, stride, labels, gof.displacements, +1, 1, layout.frames - 1);
  if (layout.has_lookahead) {
    // Back to the decoded next frame 0, exactly as the next GOF will use it.
    dequantize_at(layout.frames, gof.steps.lf);
  }
}

}  // namespace meshseq::codec
