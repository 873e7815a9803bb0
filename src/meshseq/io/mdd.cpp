// MDD (LightWave Motion Designer), big endian:
//   int32 frames; int32 vertices; float32 times[frames] (seconds);
//   then frames x vertices x float32[3].
// Blender's exporter (io_shape_mdd/export_mdd.py) writes one more block of
// positions between the times and the frames: the mesh at the start frame
// ("rest frame needed to keep frames in sync"), followed by the `frames`
// blocks that match the times. The two layouts differ in size by exactly one
// block, so the file size tells them apart; in Blender's the first block is
// the extra one and is skipped. The writer writes the plain layout (which is
// also what Blender's importer reads: it reads `frames` blocks after the
// times).
#include <cmath>

#include "meshseq/core/byte_io.h"
#include "meshseq/core/file.h"
#include "meshseq/io/io_internal.h"

namespace meshseq::io::internal {

StatusOr<std::unique_ptr<FormatSource>> open_mdd_source(const std::string& path, const SourceOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(InputFile file, InputFile::open(path));
  if (file.size() < 8) {
    return Truncated("{}: truncated: an MDD header needs 8 bytes, the file has {}", path, file.size());
  }
  uint8_t header[8];
  MESHSEQ_RETURN_IF_ERROR(file.read_at(0, header));
  ByteReader r(header);
  int32_t frames = 0, vertices = 0;
  (void)(r.read_be(&frames) && r.read_be(&vertices));
  if (frames < 0) return Corrupt("{}: negative frame count {} at offset 0", path, frames);
  if (vertices < 0) return Corrupt("{}: negative vertex count {} at offset 4", path, vertices);
  // Counts are checked against the file size before anything is allocated.
  const uint64_t times_end = 8 + uint64_t{4} * static_cast<uint64_t>(frames);
  if (times_end > file.size()) {
    return Truncated("{}: truncated: {} frame times need {} bytes at offset 8, the file has {}", path, frames,
                     times_end - 8, file.size());
  }
  const uint64_t frame_bytes = uint64_t{12} * static_cast<uint64_t>(vertices);
  const std::optional<uint64_t> body = checked_mul(frame_bytes, static_cast<uint64_t>(frames));
  const uint64_t rest = file.size() - times_end;
  uint64_t first_frame_offset = times_end;
  if (!body || *body > rest) {
    return Truncated(
        "{}: truncated: the header promises {} frames of {} vertices ({} bytes of positions "
        "after offset {}), the file has {} (frame {} is incomplete)",
        path, frames, vertices, body ? fmt::format("{}", *body) : std::string("more than 2^64"), times_end, rest,
        rest / frame_bytes);
  }
  if (*body == rest) {
    first_frame_offset = times_end;
  } else if (rest - *body == frame_bytes) {
    first_frame_offset = times_end + frame_bytes;  // Blender's extra rest-pose block
  } else {
    return Corrupt(
        "{}: {} bytes match neither the MDD layout of {} frames of {} vertices ({} bytes) nor "
        "Blender's, which adds one rest-pose block ({} bytes)",
        path, file.size(), frames, vertices, times_end + *body, times_end + *body + frame_bytes);
  }
  std::vector<float> times(static_cast<size_t>(frames));
  MESHSEQ_RETURN_IF_ERROR(read_floats_at(file, 8, times, std::endian::big));
  SequenceInfo info;
  info.frame_count = static_cast<uint32_t>(frames);
  info.vertex_count = static_cast<uint32_t>(vertices);
  info.frame_rate = frame_rate_from_times(times);
  info.start_time = !times.empty() && std::isfinite(times[0]) ? times[0] : 0.0;
  MESHSEQ_ASSIGN_OR_RETURN(std::optional<Connectivity> connectivity,
                           load_mesh_connectivity(options, info.vertex_count, path));
  return std::unique_ptr<FormatSource>(std::make_unique<PointCacheSource>(std::move(file), info, first_frame_offset,
                                                                          std::endian::big, std::move(connectivity)));
}

StatusOr<std::unique_ptr<FrameSink>> open_mdd_sink(const std::string& path, const SequenceInfo& info,
                                                   const SinkOptions& options) {
  if (info.frame_count > INT32_MAX || info.vertex_count > INT32_MAX) {
    return LimitExceeded("{}: {} frames of {} vertices do not fit MDD's int32 counts", path, info.frame_count,
                         info.vertex_count);
  }
  MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput out, AtomicOutput::create(path, options.overwrite));
  // Times in seconds from 0, as Blender writes them (frame / fps).
  const double fps = info.frame_rate > 0.0 ? info.frame_rate : 25.0;
  ByteWriter w;
  w.write_be<int32_t>(static_cast<int32_t>(info.frame_count));
  w.write_be<int32_t>(static_cast<int32_t>(info.vertex_count));
  MESHSEQ_RETURN_IF_ERROR(out.write(w.bytes()));
  std::vector<float> times(info.frame_count);
  for (uint32_t k = 0; k < info.frame_count; ++k) {
    times[k] = static_cast<float>(static_cast<double>(k) / fps);
  }
  std::vector<uint8_t> scratch;
  MESHSEQ_RETURN_IF_ERROR(write_floats(out, times, std::endian::big, &scratch));
  return std::unique_ptr<FrameSink>(std::make_unique<PointCacheSink>(std::move(out), info, std::endian::big));
}

}  // namespace meshseq::io::internal
