#include "meshseq/codec/container.h"

#include <cmath>
#include <cstring>

#include "meshseq/core/crc32.h"

namespace meshseq::codec {

std::vector<uint8_t> serialize_header(const FileHeader& h) {
  ByteWriter w;
  w.write_le(h.frame_count);
  w.write_le(h.vertex_count);
  w.write_le(h.face_count);
  w.write_le(h.frame_rate);
  w.write_le(h.start_time);
  w.write_le(h.gof_size);
  w.write_le(h.levels);
  w.write_le(h.clusters);
  w.write_le(static_cast<uint8_t>(h.profile));
  w.write_le(static_cast<uint8_t>((h.compensation ? 1 : 0) | (h.lookahead_reference << 1) | (h.cubic ? 4 : 0) |
                                  (h.traversal_order ? 8 : 0)));
  w.write_le(h.bbox_diagonal);
  return std::move(w.bytes());
}

StatusOr<FileHeader> parse_header(std::span<const uint8_t> payload, const DecodeOptions& limits) {
  ByteReader r(payload);
  FileHeader h;
  uint8_t profile = 0, flags = 0;
  if (!r.read_le(&h.frame_count) || !r.read_le(&h.vertex_count) || !r.read_le(&h.face_count) ||
      !r.read_le(&h.frame_rate) || !r.read_le(&h.start_time) || !r.read_le(&h.gof_size) || !r.read_le(&h.levels) ||
      !r.read_le(&h.clusters) || !r.read_le(&profile) || !r.read_le(&flags) || !r.read_le(&h.bbox_diagonal)) {
    return Corrupt("header chunk too short ({} bytes)", payload.size());
  }
  if (!r.at_end()) return Corrupt("header chunk has {} unexpected bytes", r.remaining());
  if (h.frame_count == 0 || h.vertex_count == 0) {
    return Corrupt("header: {} frames x {} vertices", h.frame_count, h.vertex_count);
  }
  if (h.frame_count > limits.max_frames) {
    return LimitExceeded("header: {} frames exceed the decoder limit of {}", h.frame_count, limits.max_frames);
  }
  if (h.vertex_count > limits.max_vertices) {
    return LimitExceeded("header: {} vertices exceed the decoder limit of {}", h.vertex_count, limits.max_vertices);
  }
  if (h.levels > kMaxLevels) return Corrupt("header: {} lifting levels", h.levels);
  if (h.clusters == 0 || h.clusters > kMaxClusters) return Corrupt("header: {} clusters", h.clusters);
  if (h.gof_size == 0 || h.gof_size > h.frame_count) {
    if (h.gof_size == 0) return Corrupt("header: GOF size 0");
    h.gof_size = h.frame_count;  // a GOF longer than the sequence is the sequence
  }
  if (h.gof_size < h.frame_count && h.gof_size % (1u << h.levels) != 0) {
    return Corrupt("header: GOF size {} is not a multiple of 2^{}", h.gof_size, h.levels);
  }
  if (profile > 1) return Unsupported("header: unknown profile {}", profile);
  h.profile = static_cast<Profile>(profile);
  if (flags > 15) return Unsupported("header: unknown flags {:#x}", flags);
  h.compensation = flags & 1;
  h.lookahead_reference = (flags >> 1) & 1;
  h.cubic = (flags >> 2) & 1;
  h.traversal_order = (flags >> 3) & 1;
  if (!std::isfinite(h.frame_rate) || h.frame_rate < 0 || !std::isfinite(h.start_time) ||
      !std::isfinite(h.bbox_diagonal) || h.bbox_diagonal < 0) {
    return Corrupt("header: invalid frame rate, start time or bounding box");
  }
  const uint64_t gof_bytes = (uint64_t{h.gof_size} + 1) * h.vertex_count * 3 * 8;
  if (gof_bytes > limits.max_gof_bytes) {
    return LimitExceeded("header: a GOF of {} frames x {} vertices needs {} bytes, over the decoder limit of {}",
                         h.gof_size, h.vertex_count, gof_bytes, limits.max_gof_bytes);
  }
  return h;
}

Header public_header(const FileHeader& h, uint16_t format_version) {
  Header p;
  p.format_version = format_version;
  p.frame_count = h.frame_count;
  p.vertex_count = h.vertex_count;
  p.face_count = h.face_count;
  p.frame_rate = h.frame_rate;
  p.start_time = h.start_time;
  p.profile = h.profile;
  p.gof_size = h.gof_size;
  p.gof_count = h.gof_count();
  p.levels = h.levels;
  p.clusters = h.clusters;
  p.compensation = h.compensation;
  p.bbox_diagonal = h.bbox_diagonal;
  return p;
}

void append_chunk(ByteWriter& out, ChunkType type, std::span<const uint8_t> payload) {
  const size_t start = out.size();
  out.write_le(static_cast<uint8_t>(type));
  out.write_le(static_cast<uint32_t>(payload.size()));
  out.write_bytes(payload);
  out.write_le(crc32(std::span<const uint8_t>(out.bytes()).subspan(start)));
}

Status read_chunk(const ByteSource& src, uint64_t offset, ChunkType expected, std::vector<uint8_t>* payload,
                  uint64_t* next_offset) {
  uint8_t head[5];
  if (offset > src.size() || src.size() - offset < kChunkOverhead) {
    return Truncated("{}: truncated: chunk '{}' expected at offset {}, file has {} bytes", src.name(),
                     static_cast<char>(expected), offset, src.size());
  }
  MESHSEQ_RETURN_IF_ERROR(src.read_at(offset, head));
  if (head[0] != static_cast<uint8_t>(expected)) {
    return Corrupt("{}: offset {}: expected chunk '{}', found type {:#04x}", src.name(), offset,
                   static_cast<char>(expected), head[0]);
  }
  uint32_t length = 0;
  std::memcpy(&length, head + 1, 4);
  if constexpr (std::endian::native == std::endian::big) length = byteswap_value(length);
  if (length > src.size() - offset - kChunkOverhead) {
    return Truncated("{}: offset {}: chunk '{}' of {} bytes runs past the end of the file ({} bytes)", src.name(),
                     offset, static_cast<char>(expected), length, src.size());
  }
  payload->resize(length);
  MESHSEQ_RETURN_IF_ERROR(src.read_at(offset + 5, *payload));
  uint8_t crc_bytes[4];
  MESHSEQ_RETURN_IF_ERROR(src.read_at(offset + 5 + length, crc_bytes));
  uint32_t stored = 0;
  std::memcpy(&stored, crc_bytes, 4);
  if constexpr (std::endian::native == std::endian::big) stored = byteswap_value(stored);
  const uint32_t actual = crc32(*payload, crc32(std::span<const uint8_t>(head, 5)));
  if (stored != actual) {
    return Corrupt("{}: offset {}: chunk '{}' fails its CRC check (stored {:08x}, computed {:08x})", src.name(), offset,
                   static_cast<char>(expected), stored, actual);
  }
  *next_offset = offset + kChunkOverhead + length;
  return {};
}

std::vector<uint8_t> serialize_index(std::span<const uint64_t> gof_offsets) {
  ByteWriter w;
  w.write_varint(gof_offsets.size());
  uint64_t previous = 0;
  for (uint64_t o : gof_offsets) {
    w.write_varint(o - previous);
    previous = o;
  }
  return std::move(w.bytes());
}

StatusOr<std::vector<uint64_t>> parse_index(std::span<const uint8_t> payload, uint32_t gof_count, uint64_t file_size) {
  ByteReader r(payload);
  uint64_t count = 0;
  if (!r.read_varint(&count)) return Corrupt("index: count truncated");
  if (count != gof_count) return Corrupt("index: {} GOF entries, the header implies {}", count, gof_count);
  std::vector<uint64_t> offsets;
  offsets.reserve(gof_count);
  uint64_t previous = 0;
  for (uint64_t g = 0; g < count; ++g) {
    uint64_t delta = 0;
    if (!r.read_varint(&delta)) return Corrupt("index: entry {} truncated", g);
    if ((g > 0 && delta < kChunkOverhead) || delta > file_size - previous) {
      return Corrupt("index: entry {} points outside the file", g);
    }
    previous += delta;
    offsets.push_back(previous);
  }
  if (!r.at_end()) return Corrupt("index: {} trailing bytes", r.remaining());
  return offsets;
}

}  // namespace meshseq::codec
