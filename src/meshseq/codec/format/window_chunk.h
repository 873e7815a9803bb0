// The payload of a 'G' chunk in a file coded with the trajectory KLT
// (FileHeader::transform == Transform::kKlt, format version 3;
// docs/FORMAT.md), one window of frames:
//   varint window index, varint first frame, varint frames, u8 flags (0)
//   f32 coefficient step, varint components K, varint frames of the first
//   coefficient stream
//   streams, each varint length + range-coded bytes:
//     basis, coefficients (first), coefficients (second)
// Only the framing is here: what the streams hold is trajectory_klt.h's.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/format/container.h"
#include "meshseq/core/status.h"

namespace meshseq::codec {

// A window's fields and its streams (when parsed, spans into the payload).
struct WindowChunk {
  uint32_t index = 0;
  uint32_t first_frame = 0;
  uint32_t frames = 0;
  float step = 0.0f;          // of every coefficient
  uint32_t components = 0;    // K, at most 3 x frames
  uint32_t first_stream = 0;  // coefficient frames (3 components each) in the first stream
  std::span<const uint8_t> basis, first, second;

  // Coefficient frames: three components each (x y z of a spatial frame).
  uint32_t coefficient_frames() const { return (components + 2) / 3; }
};

std::vector<uint8_t> serialize_window_chunk(const WindowChunk& chunk);

// Checks every field (the window's place in the file, a positive step up to
// kMaxStep, K and the split within bounds) and every stream's length
// against the payload. The spans point into `payload`.
StatusOr<WindowChunk> parse_window_chunk(std::span<const uint8_t> payload, const FileHeader& header,
                                         uint32_t expected_index);

}  // namespace meshseq::codec
