#include "meshseq/codec/encoder_input.h"

#include <algorithm>
#include <cmath>

#include "meshseq/codec/quantization.h"

namespace meshseq::codec {
namespace {

// Frames of a source with its vertices renumbered: vertex d of the view is
// vertex order[d] of the source.
class PermutedSource final : public FrameSource {
 public:
  PermutedSource(FrameSource& source, std::vector<uint32_t> order)
      : source_(source), order_(std::move(order)), buffer_(source.info().floats_per_frame()) {}
  const SequenceInfo& info() const override { return source_.info(); }
  const Connectivity* connectivity() const override { return nullptr; }
  Status read_frame(uint32_t index, std::span<float> xyz) override {
    MESHSEQ_RETURN_IF_ERROR(source_.read_frame(index, buffer_));
    for (size_t d = 0; d < order_.size(); ++d) {
      for (size_t a = 0; a < 3; ++a) xyz[3 * d + a] = buffer_[3 * size_t{order_[d]} + a];
    }
    return {};
  }

 private:
  FrameSource& source_;
  std::vector<uint32_t> order_;
  std::vector<float> buffer_;
};

// Sum of squared deviations of a frame from its per-axis mean (the
// denominator of the KG error).
double frame_spread(std::span<const float> f) {
  double mean[3] = {0, 0, 0};
  const size_t n = f.size() / 3;
  for (size_t i = 0; i < n; ++i) {
    for (size_t a = 0; a < 3; ++a) mean[a] += f[3 * i + a];
  }
  for (double& m : mean) m /= static_cast<double>(n);
  double s = 0;
  for (size_t i = 0; i < n; ++i) {
    for (size_t a = 0; a < 3; ++a) s += (f[3 * i + a] - mean[a]) * (f[3 * i + a] - mean[a]);
  }
  return s;
}

}  // namespace

Status RangeCheckedSource::read_frame(uint32_t index, std::span<float> xyz) {
  MESHSEQ_RETURN_IF_ERROR(source_.read_frame(index, xyz));
  for (size_t i = 0; i < xyz.size(); ++i) {
    if (!std::isfinite(xyz[i])) {
      return InvalidArgument("frame {}: vertex {}: coordinate {} is not finite", index, i / 3, xyz[i]);
    }
    if (std::fabs(double{xyz[i]}) > kMaxCoordinate) {
      return LimitExceeded("frame {}: vertex {}: coordinate {} is beyond the codec's range (+-2^64)", index, i / 3,
                           xyz[i]);
    }
  }
  return {};
}

std::unique_ptr<FrameSource> make_permuted_source(FrameSource& source, std::vector<uint32_t> order) {
  return std::make_unique<PermutedSource>(source, std::move(order));
}

float bbox_diagonal(std::span<const float> frame) {
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < frame.size(); i += 3) {
    for (size_t a = 0; a < 3; ++a) lo[a] = std::min(lo[a], frame[i + a]), hi[a] = std::max(hi[a], frame[i + a]);
  }
  double d = 0;
  for (size_t a = 0; a < 3; ++a) d += double(hi[a] - lo[a]) * double(hi[a] - lo[a]);
  return static_cast<float>(std::sqrt(d));
}

Status GofReader::read(uint32_t g, const GofLayout& layout, Carry& carry, HugeVector<float>& frames,
                       HugeVector<float>& originals) {
  if (g == 0) {
    carry.original.resize(stride_);
    MESHSEQ_RETURN_IF_ERROR(source_.read_frame(0, carry.original));
  }
  const uint32_t first = g * h_.gof_size;
  frames.assign((size_t{layout.frames} + 1) * stride_, 0.0f);
  std::copy(carry.original.begin(), carry.original.end(), frames.begin());
  const uint32_t count = layout.frames + (layout.has_lookahead ? 1 : 0);
  for (uint32_t t = 1; t < count; ++t) {
    MESHSEQ_RETURN_IF_ERROR(
        source_.read_frame(first + t, std::span<float>(frames).subspan(size_t{t} * stride_, stride_)));
  }
  const auto end_of_gof = frames.begin() + static_cast<std::ptrdiff_t>(size_t{layout.frames} * stride_);
  originals.assign(frames.begin(), end_of_gof);
  if (layout.has_lookahead) carry.original.assign(end_of_gof, frames.end());
  return {};
}

double GofReader::spread(const HugeVector<float>& originals) const {
  double s = 0;
  for (size_t o = 0; o < originals.size(); o += stride_)
    s += frame_spread(std::span<const float>(originals).subspan(o, stride_));
  return s;
}

}  // namespace meshseq::codec
