// The public header's reading, writing and error metrics (the last sections
// of meshseq/meshseq.h), over the readers and writers of io/ and the
// accumulator of metrics/.
#include <algorithm>

#include "meshseq/core/sequence.h"
#include "meshseq/core/status.h"
#include "meshseq/io/formats.h"
#include "meshseq/meshseq.h"
#include "meshseq/metrics/metrics.h"

namespace meshseq {

namespace {

io::SourceOptions source_options(const ReadOptions& o) {
  io::SourceOptions s;
  s.mesh_path = o.mesh_path;
  s.start_number = o.start_number;
  s.note = o.note;
  return s;
}

ReconstructionError public_error(const ErrorMetrics& m) {
  ReconstructionError e;
  e.kg_error_percent = m.kg_error_percent;
  e.rmse = m.rmse;
  e.max_abs_error = m.max_abs_error;
  e.psnr_db = m.psnr_db;
  return e;
}

// Every frame of `source`, appended as decoded: memory grows with the frames
// actually read, not with what a (possibly hostile) header announces.
StatusOr<SequenceData> read_frames(FrameSource& source) {
  SequenceData d;
  d.info = source.info();
  if (const Connectivity* c = source.connectivity()) d.connectivity = *c;
  const size_t stride = d.info.floats_per_frame();
  std::vector<float> frame(stride);
  for (uint32_t k = 0; k < d.info.frame_count; ++k) {
    MESHSEQ_RETURN_IF_ERROR(source.read_frame(k, frame));
    if (k == 0) d.positions.reserve(std::min<size_t>(stride * d.info.frame_count, stride * 64));
    d.positions.insert(d.positions.end(), frame.begin(), frame.end());
  }
  return d;
}

}  // namespace

StatusOr<std::unique_ptr<FrameSource>> open_sequence(const std::string& path, const ReadOptions& options) {
  return io::open_source(path, source_options(options));
}

StatusOr<SequenceData> read_sequence(const std::string& path, const ReadOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<FrameSource> source, open_sequence(path, options));
  return no_throw(path, [&] { return read_frames(*source); });
}

StatusOr<std::unique_ptr<FrameSink>> create_sequence(const std::string& path, const SequenceInfo& info,
                                                     const Connectivity* connectivity, const WriteOptions& options) {
  io::SinkOptions s;
  s.overwrite = options.overwrite;
  s.start_number = options.start_number;
  return io::open_sink(path, info, connectivity, s);
}

Status write_sequence(const std::string& path, const SequenceInfo& info, std::span<const float> positions,
                      const Connectivity* connectivity, const WriteOptions& options) {
  const size_t stride = info.floats_per_frame();
  if (positions.size() != stride * info.frame_count) {
    return InvalidArgument("{}: {} floats for {} frames x {} vertices x 3", path, positions.size(), info.frame_count,
                           info.vertex_count);
  }
  MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<FrameSink> sink, create_sequence(path, info, connectivity, options));
  for (uint32_t k = 0; k < info.frame_count; ++k) {
    MESHSEQ_RETURN_IF_ERROR(sink->write_frame(positions.subspan(stride * k, stride)));
  }
  return sink->finish();
}

StatusOr<ReconstructionError> compare(FrameSource& reference, FrameSource& test) {
  MESHSEQ_ASSIGN_OR_RETURN(ErrorMetrics m, compare_sequences(reference, test));
  return public_error(m);
}

StatusOr<ReconstructionError> compare(const SequenceInfo& info, std::span<const float> reference,
                                      std::span<const float> test) {
  const size_t stride = info.floats_per_frame();
  if (reference.size() != stride * info.frame_count || test.size() != stride * info.frame_count) {
    return InvalidArgument("compare: {} and {} floats for {} frames x {} vertices x 3", reference.size(), test.size(),
                           info.frame_count, info.vertex_count);
  }
  if (info.frame_count == 0 || info.vertex_count == 0) {
    return InvalidArgument("compare: empty sequences ({} frames x {} vertices)", info.frame_count, info.vertex_count);
  }
  ErrorAccumulator acc(info.vertex_count);
  for (uint32_t k = 0; k < info.frame_count; ++k) {
    acc.add_frame(reference.subspan(stride * k, stride), test.subspan(stride * k, stride));
  }
  return public_error(acc.result());
}

}  // namespace meshseq
