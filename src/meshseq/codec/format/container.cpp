#include "meshseq/codec/format/container.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "meshseq/core/crc32.h"

namespace meshseq::codec {
namespace {

// The little-endian value of the sizeof(T) bytes at `p`.
template <typename T>
T load_le(const uint8_t* p) {
  T v = 0;
  std::memcpy(&v, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) v = byteswap_value(v);
  return v;
}

}  // namespace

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
  if (h.format_version() >= 3) w.write_le(static_cast<uint8_t>(h.transform));
  return std::move(w.bytes());
}

StatusOr<FileHeader> parse_header(std::span<const uint8_t> payload, const DecodeOptions& limits, uint16_t version) {
  ByteReader r(payload);
  FileHeader h;
  uint8_t profile = 0, flags = 0;
  if (!r.read_le(&h.frame_count) || !r.read_le(&h.vertex_count) || !r.read_le(&h.face_count) ||
      !r.read_le(&h.frame_rate) || !r.read_le(&h.start_time) || !r.read_le(&h.gof_size) || !r.read_le(&h.levels) ||
      !r.read_le(&h.clusters) || !r.read_le(&profile) || !r.read_le(&flags) || !r.read_le(&h.bbox_diagonal)) {
    return Corrupt("header chunk too short ({} bytes)", payload.size());
  }
  uint8_t transform = 0;
  if (version >= 3 && !r.read_le(&transform)) return Corrupt("header chunk too short ({} bytes)", payload.size());
  if (transform > 1) return Unsupported("header: unknown temporal transform {}", transform);
  h.transform = static_cast<Transform>(transform);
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
  if (h.transform == Transform::kKlt) {
    if (h.profile != Profile::kDefault || h.levels != 0 || h.clusters != 1 || h.compensation) {
      return Corrupt("header: a trajectory KLT file with profile {}, {} levels, {} clusters, compensation {}", profile,
                     h.levels, h.clusters, h.compensation);
    }
    if (h.gof_size > kMaxWindow) return Corrupt("header: window of {} frames (at most {})", h.gof_size, kMaxWindow);
  }
  // A window holds its frames, its coefficients and their quantized values.
  const uint64_t per_frame_value = h.transform == Transform::kKlt ? 12 : 8;
  const uint64_t gof_bytes = (uint64_t{h.gof_size} + 1) * h.vertex_count * 3 * per_frame_value;
  if (gof_bytes > limits.max_gof_bytes) {
    return LimitExceeded("header: a GOF of {} frames x {} vertices needs {} bytes, over the decoder limit of {}",
                         h.gof_size, h.vertex_count, gof_bytes, limits.max_gof_bytes);
  }
  return h;
}

Header public_header(const FileHeader& h) {
  Header p;
  p.format_version = h.format_version();
  p.frame_count = h.frame_count;
  p.vertex_count = h.vertex_count;
  p.face_count = h.face_count;
  p.frame_rate = h.frame_rate;
  p.start_time = h.start_time;
  p.profile = h.profile;
  p.transform = h.transform;
  p.gof_size = h.gof_size;
  p.gof_count = h.gof_count();
  p.levels = h.levels;
  p.clusters = h.clusters;
  p.compensation = h.compensation;
  p.bbox_diagonal = h.bbox_diagonal;
  return p;
}

void write_stream(ByteWriter& w, std::span<const uint8_t> s) {
  w.write_varint(s.size());
  w.write_bytes(s);
}

bool read_stream(ByteReader& r, std::span<const uint8_t>* s) {
  uint64_t n = 0;
  return r.read_varint(&n) && n <= r.remaining() && r.read_span(static_cast<size_t>(n), s);
}

void append_chunk(ByteWriter& out, ChunkType type, std::span<const uint8_t> payload) {
  const size_t start = out.size();
  out.write_le(static_cast<uint8_t>(type));
  out.write_le(static_cast<uint32_t>(payload.size()));
  out.write_bytes(payload);
  out.write_le(crc32(std::span<const uint8_t>(out.bytes()).subspan(start)));
}

std::vector<uint8_t> framed_chunk(ChunkType type, std::span<const uint8_t> payload) {
  ByteWriter w;
  append_chunk(w, type, payload);
  return std::move(w.bytes());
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
  const uint32_t length = load_le<uint32_t>(head + 1);
  if (length > src.size() - offset - kChunkOverhead) {
    return Truncated("{}: offset {}: chunk '{}' of {} bytes runs past the end of the file ({} bytes)", src.name(),
                     offset, static_cast<char>(expected), length, src.size());
  }
  payload->resize(length);
  MESHSEQ_RETURN_IF_ERROR(src.read_at(offset + 5, *payload));
  uint8_t crc_bytes[4];
  MESHSEQ_RETURN_IF_ERROR(src.read_at(offset + 5 + length, crc_bytes));
  const uint32_t stored = load_le<uint32_t>(crc_bytes);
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

Status ContainerWriter::write(std::span<const uint8_t> bytes) {
  offset_ += bytes.size();
  return out_.write(bytes);
}

Status ContainerWriter::begin(const FileHeader& header, std::span<const uint8_t> connectivity) {
  ByteWriter w;
  w.write_bytes(kMagic.data(), kMagic.size());
  w.write_le(header.format_version());
  w.write_le(uint16_t{0});  // reserved
  append_chunk(w, ChunkType::kHeader, serialize_header(header));
  append_chunk(w, ChunkType::kConnectivity, connectivity);
  return write(w.bytes());
}

Status ContainerWriter::add_gof(std::span<const uint8_t> chunk) {
  gof_offsets_.push_back(offset_);
  return write(chunk);
}

Status ContainerWriter::finish(const std::vector<uint8_t>* model) {
  ByteWriter w;
  const uint64_t index_offset = offset_;
  append_chunk(w, ChunkType::kIndex, serialize_index(gof_offsets_));
  if (model) append_chunk(w, ChunkType::kModel, *model);
  w.write_le(index_offset);
  w.write_bytes(kTrailerMagic.data(), kTrailerMagic.size());
  return write(w.bytes());
}

StatusOr<FileHead> read_head(const ByteSource& src, const DecodeOptions& limits) {
  const std::string& name = src.name();
  if (src.size() < kPreambleBytes + kTrailerBytes) {
    return Truncated("{}: {} bytes is too short for a .msq file", name, src.size());
  }
  uint8_t pre[kPreambleBytes];
  MESHSEQ_RETURN_IF_ERROR(src.read_at(0, pre));
  if (!std::equal(kMagic.begin(), kMagic.end(), pre)) {
    return Corrupt("{}: not a .msq file (bad magic at offset 0)", name);
  }
  FileHead head;
  head.version = static_cast<uint16_t>(pre[8] | pre[9] << 8);
  if (head.version < kOldestFormatVersion || head.version > kFormatVersion) {
    return Unsupported("{}: format version {} (offset 8), this decoder reads versions {} to {}", name, head.version,
                       kOldestFormatVersion, kFormatVersion);
  }
  std::vector<uint8_t> payload;
  uint64_t next = 0;
  MESHSEQ_RETURN_IF_ERROR(read_chunk(src, kPreambleBytes, ChunkType::kHeader, &payload, &next));
  auto header = parse_header(payload, limits, head.version);
  if (!header.ok()) return std::move(header).take_status().context(fmt::format("{}: offset {}", name, kPreambleBytes));
  head.header = *header;
  head.connectivity_offset = next;
  MESHSEQ_RETURN_IF_ERROR(read_chunk(src, next, ChunkType::kConnectivity, &head.connectivity, &head.first_gof));
  return head;
}

namespace {

// The offset just past the optional 'M' chunk at `at` (before the trailer
// at `end`), or `at` when there is none there.
uint64_t skip_model_chunk(const ByteSource& src, uint64_t at, uint64_t end) {
  uint8_t head[5];
  if (at == end || end - at < kChunkOverhead || !src.read_at(at, head).ok() ||
      head[0] != static_cast<uint8_t>(ChunkType::kModel)) {
    return at;
  }
  return load_le<uint32_t>(head + 1) == end - at - kChunkOverhead ? end : at;
}

}  // namespace

StatusOr<FileTail> read_tail(const ByteSource& src, const FileHead& head) {
  const std::string& name = src.name();
  uint8_t trailer[kTrailerBytes];
  const uint64_t trailer_offset = src.size() - kTrailerBytes;
  MESHSEQ_RETURN_IF_ERROR(src.read_at(trailer_offset, trailer));
  if (!std::equal(kTrailerMagic.begin(), kTrailerMagic.end(), trailer + 8)) {
    return Truncated("{}: no index trailer at offset {} (the file is truncated or was not finished)", name,
                     trailer_offset);
  }
  FileTail tail;
  const uint64_t index_offset = load_le<uint64_t>(trailer);
  if (index_offset < head.first_gof || index_offset >= trailer_offset) {
    return Corrupt("{}: offset {}: index offset {} is outside the file", name, trailer_offset, index_offset);
  }
  std::vector<uint8_t> payload;
  uint64_t next = 0;
  MESHSEQ_RETURN_IF_ERROR(read_chunk(src, index_offset, ChunkType::kIndex, &payload, &next));
  const uint64_t after_model = skip_model_chunk(src, next, trailer_offset);
  if (after_model != next) tail.model_offset = next, next = after_model;
  if (next != trailer_offset) {
    return Corrupt("{}: offset {}: {} unexpected bytes between the index and the trailer", name, next,
                   trailer_offset - next);
  }
  auto offsets = parse_index(payload, head.header.gof_count(), index_offset);
  if (!offsets.ok()) return std::move(offsets).take_status().context(fmt::format("{}: offset {}", name, index_offset));
  tail.gof_offsets = std::move(*offsets);
  if (tail.gof_offsets.empty() || tail.gof_offsets.front() != head.first_gof) {
    return Corrupt("{}: offset {}: the index does not start at the first GOF chunk ({})", name, index_offset,
                   head.first_gof);
  }
  tail.index_offset = index_offset;
  return tail;
}

Status read_gof_chunk(const ByteSource& src, const FileTail& tail, uint32_t g, std::vector<uint8_t>* payload) {
  uint64_t next = 0;
  MESHSEQ_RETURN_IF_ERROR(read_chunk(src, tail.gof_offsets[g], ChunkType::kGof, payload, &next));
  const uint64_t expected_end = g + 1 < tail.gof_offsets.size() ? tail.gof_offsets[g + 1] : tail.index_offset;
  if (next != expected_end) {
    return Corrupt("{}: offset {}: GOF {} chunk ends at {}, the index says {}", src.name(), tail.gof_offsets[g], g,
                   next, expected_end);
  }
  return {};
}

}  // namespace meshseq::codec
