// Quantization: the value ranges both sides agree on, the quantizer steps a
// file may hold, and the mapping between coordinates and quantized values.
//
// Uniform scalar quantization, mid-tread: a value v at step q becomes the
// integer k = round(v / q), reconstructed as k q. The paper profile codes k
// itself. The default profile quantizes by DPCM around a spatial prediction
// (spatial_quantizer.h) and keeps its values in fixed point, 1/16 of a step
// (kFractionBits), so that a prediction such as a neighbour mean need not be
// rounded to the step grid: its quantized values are k 2^kFractionBits plus
// the prediction's fraction, reconstructed as value x q / 2^kFractionBits.
// value_shift() says which units a file's quantized values are in.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/format/container.h"

namespace meshseq::codec {

// Largest |quantized value| of the paper profile's coder (and of the
// displacement vectors); larger means corrupt data.
inline constexpr int32_t kMaxQuantized = 1 << 28;

// The default profile's fixed point: values in 1/kFractionOne of a step, at
// most kMaxSpatialValue in magnitude.
inline constexpr int kFractionBits = 4;
inline constexpr int32_t kFractionOne = 1 << kFractionBits;
inline constexpr int64_t kMaxSpatialValue = int64_t{1} << 30;

// The largest quantizer or displacement step a chunk may hold (docs/FORMAT.md,
// "Decoder limits"). Quantized values are within +-2^28 steps and the
// synthesis of at most 10 lifting levels plus the displacement vectors
// multiplies magnitudes by less than 2^8: every reconstructed coordinate
// stays below 2^116, so a decoded frame is finite whatever the file says.
inline constexpr float kMaxStep = 0x1p80f;
// The coordinates the encoder takes (LimitExceeded beyond). Every subband of
// such input stays below 2^68 in magnitude, so a step of kMaxStep already
// quantizes it to zeros: the encoder clamps larger steps (an unreachable rate
// target) to kMaxStep without changing a value.
inline constexpr double kMaxCoordinate = 0x1p64;

// log2 of the units per step of a file's quantized values (0 paper, 4 default).
int value_shift(const FileHeader& header);

// A quantized value as a coordinate: float(q) * (step * 2^-shift).
inline float dequantize(int32_t q, float step, int shift) {
  return static_cast<float>(q) * (step * (1.0f / static_cast<float>(1 << shift)));
}
// A frame of quantized values (3 per vertex) into coordinates.
void dequantize_frame(const int32_t* q, size_t stride, const std::array<float, 3>& step, int shift, float* out);

// Encoder: round(v / step) within +-kMaxQuantized, for a frame.
void quantize_frame(std::span<const float> values, const std::array<float, 3>& step, int32_t* q);

// A frame of coordinates on the default profile's fixed-point grid of
// `step` (rounded, within +-kMaxSpatialValue): how the LF stream's first
// frame refers to frame 0 of its GOF.
std::vector<int32_t> to_fixed_point(std::span<const float> frame, const std::array<float, 3>& step);

// Encoder: `step` made usable for the values of `frames` (axis `axis` of
// each, 3 values per vertex, `stride` floats): no finer than their largest
// magnitude allows within the decoder's range for the profile's quantized
// values (with a factor 2 to spare), at most kMaxStep, and a positive
// number (an unreachable rate target can drive it to infinity or NaN).
void bound_step(float& step, std::span<const float* const> frames, size_t stride, size_t axis, Profile profile);

}  // namespace meshseq::codec
