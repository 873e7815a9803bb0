// What the encoder reads: the source's frames checked against the codec's
// range, in the order the vertices are coded in, and GOF by GOF (each with
// its look-ahead frame, read once).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "meshseq/codec/format/container.h"
#include "meshseq/codec/gof_encoder.h"
#include "meshseq/codec/gof_layout.h"
#include "meshseq/core/huge_pages.h"
#include "meshseq/core/sequence.h"

namespace meshseq::codec {

// The source's frames, refused when a coordinate is not finite
// (InvalidArgument) or beyond the codec's range, +-kMaxCoordinate
// (LimitExceeded; quantization.h).
class RangeCheckedSource final : public FrameSource {
 public:
  explicit RangeCheckedSource(FrameSource& source) : source_(source) {}
  const SequenceInfo& info() const override { return source_.info(); }
  const Connectivity* connectivity() const override { return source_.connectivity(); }
  Status read_frame(uint32_t index, std::span<float> xyz) override;

 private:
  FrameSource& source_;
};

// Frames of a source with its vertices renumbered: vertex d of the view is
// vertex order[d] of the source (the connectivity coder's order, when the
// permutation is not sent).
std::unique_ptr<FrameSource> make_permuted_source(FrameSource& source, std::vector<uint32_t> order);

// The diagonal of a frame's bounding box.
float bbox_diagonal(std::span<const float> frame);

// Reads the frames of one GOF after another: frame 0 is the look-ahead of the
// previous GOF, read once.
class GofReader {
 public:
  GofReader(FrameSource& source, const FileHeader& h) : source_(source), h_(h), stride_(size_t{h.vertex_count} * 3) {}

  // Fills `frames` ((n + 1) x 3V, look-ahead included) and `originals` (the
  // n frames of the GOF) for GOF g, and the carry's next frame 0.
  Status read(uint32_t g, const GofLayout& layout, Carry& carry, HugeVector<float>& frames,
              HugeVector<float>& originals);

  // Sum over the frames of their squared deviations from their per-axis
  // means (the denominator of the KG error).
  double spread(const HugeVector<float>& originals) const;

 private:
  FrameSource& source_;
  const FileHeader& h_;
  size_t stride_;
};

}  // namespace meshseq::codec
