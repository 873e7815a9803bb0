#include "meshseq/codec/format/gof_chunk.h"

#include <cmath>

#include "meshseq/codec/quantization.h"
#include "meshseq/core/byte_io.h"

namespace meshseq::codec {
namespace {

bool valid_step(float s) { return std::isfinite(s) && s > 0.0f && s <= kMaxStep; }

// The fields before the streams; `levels` HF steps.
Status parse_fields(ByteReader& r, const FileHeader& header, uint32_t expected_index, GofChunk& c) {
  uint64_t index = 0, first = 0, frames = 0;
  uint8_t flags = 0, mode = 0;
  if (!r.read_varint(&index) || !r.read_varint(&first) || !r.read_varint(&frames) || !r.read_le(&flags)) {
    return Corrupt("GOF header truncated");
  }
  const uint64_t expected_first = uint64_t{expected_index} * header.gof_size;
  const uint32_t expected_frames = header.gof_frames(expected_index);
  if (index != expected_index || first != expected_first || frames != expected_frames ||
      flags != (header.gof_has_lookahead(expected_index) ? 1 : 0)) {
    return Corrupt("GOF {} header says GOF {} (frames {}..+{}), expected frames {}..+{}", expected_index, index, first,
                   frames, expected_first, expected_frames);
  }
  c.index = expected_index;
  c.first_frame = static_cast<uint32_t>(first);
  c.frames = expected_frames;
  c.has_lookahead = flags & 1;
  for (float& s : c.steps.lf) {
    if (!r.read_le(&s)) return Corrupt("GOF steps truncated");
  }
  c.steps.hf.resize(header.levels);
  for (auto& level : c.steps.hf) {
    for (float& s : level) {
      if (!r.read_le(&s)) return Corrupt("GOF steps truncated");
    }
  }
  for (float s : c.steps.lf) {
    if (!valid_step(s)) return Corrupt("GOF LF step {} is not a positive number up to 2^80", s);
  }
  for (const auto& level : c.steps.hf) {
    for (float s : level) {
      if (!valid_step(s)) return Corrupt("GOF HF step {} is not a positive number up to 2^80", s);
    }
  }
  if (!r.read_le(&mode) || !r.read_le(&c.displacement_step)) return Corrupt("GOF cluster mode truncated");
  if (mode > 2) return Corrupt("GOF cluster mode {}", mode);
  c.cluster_mode = static_cast<ClusterMode>(mode);
  const float d = c.displacement_step;
  if (!std::isfinite(d) || d < 0.0f || d > kMaxStep) {
    return Corrupt("GOF displacement step {} is not 0 or a positive number up to 2^80", d);
  }
  return {};
}

}  // namespace

std::vector<uint8_t> serialize_gof_chunk(const GofChunk& c) {
  ByteWriter w;
  w.write_varint(c.index);
  w.write_varint(c.first_frame);
  w.write_varint(c.frames);
  w.write_le(static_cast<uint8_t>(c.has_lookahead ? 1 : 0));
  for (float s : c.steps.lf) w.write_le(s);
  for (const auto& level : c.steps.hf) {
    for (float s : level) w.write_le(s);
  }
  w.write_le(static_cast<uint8_t>(c.cluster_mode));
  w.write_le(c.displacement_step);
  if (c.cluster_mode == ClusterMode::kNew) write_stream(w, c.labels);
  write_stream(w, c.displacements);
  write_stream(w, c.lf);
  for (std::span<const uint8_t> s : c.hf) write_stream(w, s);
  return std::move(w.bytes());
}

StatusOr<GofChunk> parse_gof_chunk(std::span<const uint8_t> payload, const FileHeader& header,
                                   uint32_t expected_index) {
  ByteReader r(payload);
  GofChunk c;
  MESHSEQ_RETURN_IF_ERROR(parse_fields(r, header, expected_index, c));
  if (c.cluster_mode == ClusterMode::kNew && !read_stream(r, &c.labels)) {
    return Truncated("GOF label stream truncated");
  }
  if (!read_stream(r, &c.displacements)) return Truncated("GOF displacement stream truncated");
  if (!read_stream(r, &c.lf)) return Truncated("GOF LF stream truncated");
  c.hf.resize(header.levels);
  for (uint32_t j = 0; j < header.levels; ++j) {
    if (!read_stream(r, &c.hf[j])) return Truncated("GOF HF level {} stream truncated", j + 1);
  }
  if (!r.at_end()) return Corrupt("GOF chunk has {} trailing bytes", r.remaining());
  return c;
}

}  // namespace meshseq::codec
