// Geometry compensation (paper section 3.1, eq. 1-6).
//
// The vertices are split into N clusters; for every frame t of a GOF each
// cluster gets one displacement vector, the mean over its vertices of
// f_t(i) - f_ref(t)(i). Frames are compensated by subtracting their
// cluster's vector: x_t(i) = f_t(i) - V_t(cluster(i)). The reference frame is
// frame 0 of the GOF for t inside the GOF (eq. 1, 3, 5).
//
// The look-ahead frame (the first frame of the next GOF) is displaced "on
// the last frame of the treated GOF" (3.1), which after compensation lies on
// frame 0. Two ways to send that:
//   kLastFrame (the paper's profile): the vector is eq. 2/4's
//     V_{T+1->T}, relative to the last frame, and the look-ahead is moved by
//     V_{T+1->T} + V_{T->1}, onto the compensated last frame;
//   kFirstFrame (default profile): the vector is V_{T+1->1} directly.
// Both put the look-ahead where the compensated GOF is. Subtracting only
// V_{T+1->T} (eq. 6 read literally) leaves the look-ahead where the
// uncompensated frame T was and makes every level's last HF frame absorb the
// whole GOF's motion: compensation then loses to none, contradicting the
// paper's own results (docs/DECISIONS.md, "The look-ahead frame's
// compensation"), so it is not what the paper meant.
//
// The vectors are quantized with a step both sides know and coded
// losslessly; compensation and its inverse use the dequantized vectors, so
// the decoder undoes exactly what the encoder did.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/stream_fault.h"

namespace meshseq::codec {

enum class LookaheadReference : uint8_t { kLastFrame = 0, kFirstFrame = 1 };

struct Displacements {
  uint32_t clusters = 1;
  uint32_t frames = 0;  // GOF frames + look-ahead; frame 0 is always zero
  float step = 0.0f;
  // The last entry is a look-ahead vector relative to the frame before it
  // (LookaheadReference::kLastFrame).
  bool lookahead_chained = false;
  // q[(t * clusters + c) * 3 + axis]: the quantized vectors as sent.
  std::vector<int32_t> q;

  int64_t sent(uint32_t t, uint32_t c, int axis) const {
    return q[(size_t{t} * clusters + c) * 3 + static_cast<size_t>(axis)];
  }
  // The displacement applied to frame t (dequantized).
  float vector(uint32_t t, uint32_t c, int axis) const {
    int64_t v = sent(t, c, axis);
    if (lookahead_chained && t + 1 == frames && t >= 1) v += sent(t - 1, c, axis);
    return static_cast<float>(v) * step;
  }
};

// The streams of a GOF chunk. Labels: each vertex's label, in coding
// order, down a binary tree of contexts selected by the previous vertex's
// label. Displacement vectors: per cluster and axis, predicted in time
// (linear extrapolation of the positions relative to frame 0; the look-ahead
// vector relative to the last frame, a one-frame motion, by the last
// one-frame motion), residuals coded with adaptive Exp-Golomb codes.
// Decoding fails (false, the fault in `*fault`) on corrupt or truncated
// data: a label beyond the clusters, a vector beyond +-kMaxQuantized, bytes
// left over.
std::vector<uint8_t> encode_labels(std::span<const uint8_t> labels, uint32_t clusters, std::span<const uint32_t> order);
bool decode_labels(std::span<const uint8_t> bytes, uint32_t clusters, std::span<const uint32_t> order,
                   std::vector<uint8_t>* labels, StreamFault* fault);
// `d` holds the vectors (decoding: its clusters, frames and q sized).
std::vector<uint8_t> encode_displacements(const Displacements& d, uint32_t gof_frames, bool lookahead_from_last);
bool decode_displacements(std::span<const uint8_t> bytes, uint32_t gof_frames, bool lookahead_from_last,
                          Displacements* d, StreamFault* fault);

// frames[t] -= V_t(label) (sign = -1, the encoder) or += (sign = +1, the
// decoder), for t = 1..count-1; frame buffer of `stride` = 3V floats per frame.
void apply_displacements(std::span<float> frames, size_t stride, std::span<const uint8_t> labels,
                         const Displacements& d, int sign, uint32_t first = 1, uint32_t count = UINT32_MAX);

}  // namespace meshseq::codec
