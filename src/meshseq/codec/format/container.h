// The .msq container, all of its framing (docs/FORMAT.md is the normative
// description): what the encoder writes around the coded GOFs and what the
// decoder checks before it decodes anything.
//
//   magic (8 bytes) "\x89MSQ\r\n\x1a\n", u16 format version, u16 reserved (0)
//   chunk 'H' header, chunk 'C' connectivity, chunks 'G' (one per GOF,
//   gof_chunk.h), chunk 'I' index, optionally chunk 'M' (model_chunk.h),
//   trailer: u64 offset of the 'I' chunk, "MSQ$"
//
// Every chunk: u8 type, u32 payload length, payload, u32 CRC-32 of type,
// length and payload. All integers little endian. The decoder checks every
// length against the bytes that remain before it reads or allocates.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "meshseq/core/byte_io.h"
#include "meshseq/core/file.h"
#include "meshseq/core/status.h"
#include "meshseq/meshseq.h"

namespace meshseq::codec {

inline constexpr std::array<uint8_t, 8> kMagic = {0x89, 'M', 'S', 'Q', '\r', '\n', 0x1a, '\n'};
inline constexpr std::array<uint8_t, 4> kTrailerMagic = {'M', 'S', 'Q', '$'};
// The newest format version; a file is written in the oldest version that
// holds it (version 2 without the trajectory KLT), and the decoder reads
// versions kOldestFormatVersion..kFormatVersion (docs/FORMAT.md).
inline constexpr uint16_t kFormatVersion = 3;
inline constexpr uint16_t kOldestFormatVersion = 2;
inline constexpr size_t kPreambleBytes = 12;
inline constexpr size_t kTrailerBytes = 12;
inline constexpr size_t kChunkOverhead = 9;  // type + length + crc

enum class ChunkType : uint8_t {
  kHeader = 'H',
  kConnectivity = 'C',
  kGof = 'G',
  kIndex = 'I',
  kModel = 'M',  // optional, after the index: the allocation's model (model_chunk.h); decoders skip it
};

// Format limits the encoder keeps to and the decoder checks (docs/FORMAT.md).
inline constexpr uint32_t kMaxLevels = 10;
inline constexpr uint32_t kMaxClusters = 64;
// Frames per window of the trajectory KLT (the encoder holds one window).
inline constexpr uint32_t kMaxWindow = 256;

// The temporal transform of a file's chunks (format version 3 on).
using Transform = TemporalTransform;

struct FileHeader {
  uint32_t frame_count = 0;
  uint32_t vertex_count = 0;
  uint32_t face_count = 0;
  double frame_rate = 0.0;
  double start_time = 0.0;
  uint32_t gof_size = 32;  // frames per GOF (the last GOF may be shorter)
  uint8_t levels = 4;
  uint8_t clusters = 4;
  Profile profile = Profile::kDefault;
  bool compensation = true;
  uint8_t lookahead_reference = 0;  // LookaheadReference
  bool cubic = false;               // four-tap temporal prediction (gof_layout.h)
  bool traversal_order = false;     // code vertices in the connectivity traversal's order
  float bbox_diagonal = 0.0f;       // of the first frame
  // kKlt: every chunk is a window (format/window_chunk.h) of gof_size frames
  // (the last may be shorter); levels 0, one cluster, no compensation.
  Transform transform = Transform::kLifting;

  // The format version that holds this header.
  uint16_t format_version() const { return transform == Transform::kLifting ? 2 : 3; }

  uint32_t gof_count() const { return (frame_count + gof_size - 1) / gof_size; }
  // Frames of GOF g (the last may be shorter), and whether a frame follows it.
  uint32_t gof_frames(uint32_t g) const { return std::min(gof_size, frame_count - g * gof_size); }
  bool gof_has_lookahead(uint32_t g) const { return g * gof_size + gof_frames(g) < frame_count; }
};

// What the public API shows of a header.
Header public_header(const FileHeader& h);

std::vector<uint8_t> serialize_header(const FileHeader& h);
// `version`: the file's format version (version 2 has no transform byte).
StatusOr<FileHeader> parse_header(std::span<const uint8_t> payload, const DecodeOptions& limits, uint16_t version);

// A chunk's entropy-coded stream inside its payload: varint length, bytes.
// read_stream() checks the length against what remains (false if not).
void write_stream(ByteWriter& w, std::span<const uint8_t> stream);
bool read_stream(ByteReader& r, std::span<const uint8_t>* stream);

// Appends a framed chunk to `out`.
void append_chunk(ByteWriter& out, ChunkType type, std::span<const uint8_t> payload);
// The chunk `payload` framed as `type`.
std::vector<uint8_t> framed_chunk(ChunkType type, std::span<const uint8_t> payload);

// Reads and checks (CRC, length, type) the chunk at `offset`; the payload
// goes to `payload`. Messages name the source and the offset.
Status read_chunk(const ByteSource& src, uint64_t offset, ChunkType expected, std::vector<uint8_t>* payload,
                  uint64_t* next_offset);

// The index: offsets of the GOF chunks, in order.
std::vector<uint8_t> serialize_index(std::span<const uint64_t> gof_offsets);
StatusOr<std::vector<uint64_t>> parse_index(std::span<const uint8_t> payload, uint32_t gof_count, uint64_t file_size);

// Where encoded bytes go: a file (atomically) or memory.
class ByteSink {
 public:
  virtual ~ByteSink() = default;
  virtual Status write(std::span<const uint8_t> bytes) = 0;
};

// Writes a file as it is coded: begin() the preamble with the header and
// connectivity chunks, add_gof() each framed 'G' chunk in order, finish()
// the index, the optional 'M' chunk and the trailer.
class ContainerWriter {
 public:
  explicit ContainerWriter(ByteSink& out) : out_(out) {}
  Status begin(const FileHeader& header, std::span<const uint8_t> connectivity);
  Status add_gof(std::span<const uint8_t> chunk);
  // `model`: the 'M' chunk's payload, or null for none.
  Status finish(const std::vector<uint8_t>* model);
  uint64_t bytes() const { return offset_; }

 private:
  Status write(std::span<const uint8_t> bytes);
  ByteSink& out_;
  uint64_t offset_ = 0;
  std::vector<uint64_t> gof_offsets_;
};

// What the decoder reads before the connectivity is decoded: the preamble
// (magic, format version) and the header and connectivity chunks.
struct FileHead {
  uint16_t version = 0;
  FileHeader header;
  uint64_t connectivity_offset = 0;
  std::vector<uint8_t> connectivity;  // the 'C' chunk's payload
  uint64_t first_gof = 0;             // offset of the first 'G' chunk
};
StatusOr<FileHead> read_head(const ByteSource& src, const DecodeOptions& limits);

// The rest of the framing: the trailer, the index and the optional 'M'
// chunk (only its framing is checked; its payload is for the report).
struct FileTail {
  std::vector<uint64_t> gof_offsets;
  uint64_t index_offset = 0;
  uint64_t model_offset = 0;  // 0 without an 'M' chunk
};
StatusOr<FileTail> read_tail(const ByteSource& src, const FileHead& head);

// The payload of GOF g's chunk (into `payload`, whose capacity is reused),
// checked to end where the next chunk begins.
Status read_gof_chunk(const ByteSource& src, const FileTail& tail, uint32_t g, std::vector<uint8_t>* payload);

}  // namespace meshseq::codec
