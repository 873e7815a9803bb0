// The payload of a 'G' chunk, one GOF (docs/FORMAT.md):
//   varint gof index, varint first frame, varint frames, u8 flags
//     (bit 0: has look-ahead)
//   f32 steps: LF x y z, then HF level 1..L x y z
//   u8 cluster mode (0: one cluster, 1: labels of the previous GOF, 2: new
//     labels follow), f32 displacement step
//   streams, each varint length + range-coded bytes:
//     [labels, if mode 2] displacements, LF, HF level 1..L
// Only the framing is here: what the streams hold is gof_coder.h's.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/format/container.h"
#include "meshseq/core/status.h"
#include "meshseq/meshseq.h"

namespace meshseq::codec {

enum class ClusterMode : uint8_t { kSingle = 0, kPrevious = 1, kNew = 2 };

// A chunk's fields and its streams (when parsed, spans into the payload).
struct GofChunk {
  uint32_t index = 0;
  uint32_t first_frame = 0;
  uint32_t frames = 0;
  bool has_lookahead = false;
  GofSteps steps;
  ClusterMode cluster_mode = ClusterMode::kSingle;
  float displacement_step = 0.0f;
  std::span<const uint8_t> labels;  // with kNew
  std::span<const uint8_t> displacements;
  std::span<const uint8_t> lf;
  std::vector<std::span<const uint8_t>> hf;  // per level, the finest first
};

std::vector<uint8_t> serialize_gof_chunk(const GofChunk& chunk);

// Checks every field (the GOF's place in the file, steps that are positive
// numbers up to kMaxStep, the cluster mode) and every stream's length
// against the payload. The spans point into `payload`.
StatusOr<GofChunk> parse_gof_chunk(std::span<const uint8_t> payload, const FileHeader& header, uint32_t expected_index);

}  // namespace meshseq::codec
