// PC2 (Point Cache 2), little endian: a 32-byte header
//   char magic[12] = "POINTCACHE2\0"; int32 version = 1; int32 numPoints;
//   float32 startFrame; float32 sampleRate; int32 numSamples;
// then numSamples x numPoints x float32[3]. read_frame() preads one frame.
//
// PC2 has no time base in seconds: startFrame and sampleRate (the spacing
// of the samples) are in the host application's frames. So frame_rate is 0
// (unknown) and start_time is startFrame; the writer stores start_time as
// startFrame and a sampleRate of 1 (docs/FORMATS.md).
#include <cmath>
#include <cstring>

#include "meshseq/core/byte_io.h"
#include "meshseq/core/file.h"
#include "meshseq/io/io_internal.h"

namespace meshseq::io::internal {

namespace {

constexpr char kMagic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr uint64_t kHeaderBytes = 32;

}  // namespace

StatusOr<std::unique_ptr<FormatSource>> open_pc2_source(const std::string& path, const SourceOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(InputFile file, InputFile::open(path));
  if (file.size() < kHeaderBytes) {
    return Truncated("{}: truncated: a PC2 header needs {} bytes, the file has {}", path, kHeaderBytes, file.size());
  }
  uint8_t header[kHeaderBytes];
  MESHSEQ_RETURN_IF_ERROR(file.read_at(0, header));
  if (std::memcmp(header, kMagic, sizeof kMagic) != 0) {
    return Corrupt("{}: not a PC2 file (the first 12 bytes are not \"POINTCACHE2\\0\")", path);
  }
  ByteReader r(std::span<const uint8_t>(header + 12, kHeaderBytes - 12));
  int32_t version = 0, points = 0, samples = 0;
  float start_frame = 0, sample_rate = 0;
  // Cannot fail: the reader holds exactly these 20 bytes.
  (void)(r.read_le(&version) && r.read_le(&points) && r.read_le(&start_frame) && r.read_le(&sample_rate) &&
         r.read_le(&samples));
  if (version != 1) {
    return Unsupported("{}: PC2 version {} at offset 12 (only version 1 is defined)", path, version);
  }
  if (points < 0) return Corrupt("{}: negative vertex count {} at offset 16", path, points);
  if (samples < 0) return Corrupt("{}: negative frame count {} at offset 28", path, samples);
  // Counts are checked against the file size before anything is allocated.
  const uint64_t frame_bytes = uint64_t{12} * static_cast<uint64_t>(points);
  const std::optional<uint64_t> body = checked_mul(frame_bytes, static_cast<uint64_t>(samples));
  if (!body || *body > file.size() - kHeaderBytes) {
    return Truncated(
        "{}: truncated: the header promises {} frames of {} vertices ({} bytes), the file has {} "
        "(frame {} is incomplete)",
        path, samples, points, body ? fmt::format("{}", kHeaderBytes + *body) : std::string("more than 2^64"),
        file.size(), (file.size() - kHeaderBytes) / frame_bytes);
  }
  const uint64_t expected = kHeaderBytes + *body;
  if (file.size() > expected) {
    return Corrupt(
        "{}: {} unexpected bytes after the last frame (at offset {}; {} frames of {} "
        "vertices end there)",
        path, file.size() - expected, expected, samples, points);
  }
  SequenceInfo info;
  info.frame_count = static_cast<uint32_t>(samples);
  info.vertex_count = static_cast<uint32_t>(points);
  info.frame_rate = 0.0;
  info.start_time = std::isfinite(start_frame) ? start_frame : 0.0;
  MESHSEQ_ASSIGN_OR_RETURN(std::optional<Connectivity> connectivity,
                           load_mesh_connectivity(options, info.vertex_count, path));
  return std::unique_ptr<FormatSource>(std::make_unique<PointCacheSource>(
      std::move(file), info, kHeaderBytes, std::endian::little, std::move(connectivity)));
}

StatusOr<std::unique_ptr<FrameSink>> open_pc2_sink(const std::string& path, const SequenceInfo& info,
                                                   const SinkOptions& options) {
  if (info.frame_count > INT32_MAX || info.vertex_count > INT32_MAX) {
    return LimitExceeded("{}: {} frames of {} vertices do not fit PC2's int32 counts", path, info.frame_count,
                         info.vertex_count);
  }
  MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput out, AtomicOutput::create(path, options.overwrite));
  ByteWriter w;
  w.write_bytes(kMagic, sizeof kMagic);
  w.write_le<int32_t>(1);
  w.write_le<int32_t>(static_cast<int32_t>(info.vertex_count));
  w.write_le<float>(static_cast<float>(info.start_time));
  w.write_le<float>(1.0f);
  w.write_le<int32_t>(static_cast<int32_t>(info.frame_count));
  MESHSEQ_RETURN_IF_ERROR(out.write(w.bytes()));
  return std::unique_ptr<FrameSink>(std::make_unique<PointCacheSink>(std::move(out), info, std::endian::little));
}

}  // namespace meshseq::io::internal
