// Context-based arithmetic coding of quantized coefficients (the paper's
// "simplified context-based arithmetic coder", after its reference [6]).
//
// Every coefficient (an HF value, an LF difference) is coded as a magnitude
// token of an adaptive multi-symbol model (entropy::SymbolModel: one
// range-coder step, where a binarization into zero flag, unary and mantissa
// decisions took four or more), then, when nonzero, its sign (one adaptive
// binary decision). Tokens: magnitudes below 2^D are tokens of their own;
// above, two tokens per octave (the bit under the leading one picks the
// half), followed by the bits below that, sent raw in one step; the last
// token escapes to an adaptive Exp-Golomb code (entropy::UIntModel, one per
// axis). HF: 16 tokens, D = 3 (0..7 direct, escape from 96); LF: 32 tokens,
// D = 1 (0, 1 direct, escape from 49152). Tokens rather than binary
// decisions: docs/DECISIONS.md, "Decoder speed".
//
// The contexts, per axis (x, y, z are separate subbands):
//
// HF coefficient k(t, i, axis) of a level, coded frame by frame (increasing
// t), vertex by vertex in coding order, x then y then z:
//   a = min(|k(t, previous vertex in coding order, axis)|, 64)
//   b = min(|k(t', i, axis)|, 64), t' the previous HF frame of the same level
//   d = a of axis - 1 at this vertex (0 for x)
//   magnitude context: bucket of 2a + 2b + d (9 buckets: 0, 1, 2, <5, <8,
//   <13, <24, <48, more); sign context: sign of k(t', i, axis) (motion tends
//   to keep its direction).
// LF (geometric differential coding, paper 4.1): per LF frame, per axis, the
// differences d(i) = k(i) - k(previous vertex in coding order) are coded,
// magnitude and sign with the context of the previous difference's octave
// (bit width of its magnitude, 0..10, 11 for more).
// Encoder and decoder run the same traversal (one template), so their
// contexts cannot drift apart.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/gof_layout.h"
#include "meshseq/codec/quantization.h"
#include "meshseq/codec/stream_fault.h"
#include "meshseq/entropy/range_coder.h"

namespace meshseq::codec {

// q: quantized coefficients of the GOF buffer, frame-major, stride 3V.
// order: coding order of the vertices (a permutation of 0..V-1).
std::vector<uint8_t> encode_hf_level(std::span<const int32_t> q, size_t stride, const std::vector<HfFrame>& frames,
                                     std::span<const uint32_t> order);
// Returns false on corrupt or truncated data.
bool decode_hf_level(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                     const std::vector<HfFrame>& frames, std::span<const uint32_t> order);

std::vector<uint8_t> encode_lf_frames(std::span<const int32_t> q, size_t stride, std::span<const uint32_t> lf_frames,
                                      std::span<const uint32_t> order);
bool decode_lf_frames(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                      std::span<const uint32_t> lf_frames, std::span<const uint32_t> order);

// Why and where decode_hf_level() / decode_lf_frames() failed on `bytes`
// (they decode them again into `q`).
StreamFault diagnose_hf_level(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                              const std::vector<HfFrame>& frames, std::span<const uint32_t> order);
StreamFault diagnose_lf_frames(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                               std::span<const uint32_t> lf_frames, std::span<const uint32_t> order);

}  // namespace meshseq::codec
