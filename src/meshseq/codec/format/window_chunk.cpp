#include "meshseq/codec/format/window_chunk.h"

#include <cmath>

#include "meshseq/codec/quantization.h"
#include "meshseq/core/byte_io.h"

namespace meshseq::codec {
std::vector<uint8_t> serialize_window_chunk(const WindowChunk& c) {
  ByteWriter w;
  w.write_varint(c.index);
  w.write_varint(c.first_frame);
  w.write_varint(c.frames);
  w.write_le(uint8_t{0});
  w.write_le(c.step);
  w.write_varint(c.components);
  w.write_varint(c.first_stream);
  write_stream(w, c.basis);
  write_stream(w, c.first);
  write_stream(w, c.second);
  return std::move(w.bytes());
}

StatusOr<WindowChunk> parse_window_chunk(std::span<const uint8_t> payload, const FileHeader& header,
                                         uint32_t expected_index) {
  ByteReader r(payload);
  WindowChunk c;
  uint64_t index = 0, first = 0, frames = 0, components = 0, split = 0;
  uint8_t flags = 0;
  if (!r.read_varint(&index) || !r.read_varint(&first) || !r.read_varint(&frames) || !r.read_le(&flags)) {
    return Corrupt("window header truncated");
  }
  const uint64_t expected_first = uint64_t{expected_index} * header.gof_size;
  const uint32_t expected_frames = header.gof_frames(expected_index);
  if (index != expected_index || first != expected_first || frames != expected_frames || flags != 0) {
    return Corrupt("window {} header says window {} (frames {}..+{}, flags {}), expected frames {}..+{}",
                   expected_index, index, first, frames, flags, expected_first, expected_frames);
  }
  c.index = expected_index;
  c.first_frame = static_cast<uint32_t>(first);
  c.frames = expected_frames;
  if (!r.read_le(&c.step) || !r.read_varint(&components) || !r.read_varint(&split)) {
    return Corrupt("window step and components truncated");
  }
  if (!std::isfinite(c.step) || c.step <= 0.0f || c.step > kMaxStep) {
    return Corrupt("window coefficient step {} is not a positive number up to 2^80", c.step);
  }
  if (components > 3 * uint64_t{c.frames}) {
    return Corrupt("window of {} frames has {} components (at most {})", c.frames, components, 3 * c.frames);
  }
  c.components = static_cast<uint32_t>(components);
  if (split > c.coefficient_frames()) {
    return Corrupt("window's first coefficient stream has {} of {} frames", split, c.coefficient_frames());
  }
  c.first_stream = static_cast<uint32_t>(split);
  if (!read_stream(r, &c.basis)) return Truncated("window basis stream truncated");
  if (!read_stream(r, &c.first)) return Truncated("window first coefficient stream truncated");
  if (!read_stream(r, &c.second)) return Truncated("window second coefficient stream truncated");
  if (!r.at_end()) return Corrupt("window chunk has {} trailing bytes", r.remaining());
  return c;
}

}  // namespace meshseq::codec
