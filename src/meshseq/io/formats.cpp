// Format detection, the dispatch of open_source()/open_sink(), and the one
// checker every source is wrapped in.
#include "meshseq/io/formats.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "meshseq/core/byte_io.h"
#include "meshseq/core/file.h"
#include "meshseq/io/io_internal.h"

namespace meshseq::io {

namespace internal {

void emit_note(const SourceOptions& options, const std::string& message) {
  if (options.note) {
    options.note(message);
  } else {
    std::fprintf(stderr, "meshseq: note: %s\n", message.c_str());
  }
}

std::optional<uint64_t> checked_mul(uint64_t a, uint64_t b) {
  uint64_t r = 0;
  if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
  return r;
}

double frame_rate_from_times(std::span<const float> times) {
  const size_t n = times.size();
  if (n < 2) return 0.0;
  const double t0 = times[0];
  const double dt = (static_cast<double>(times[n - 1]) - t0) / static_cast<double>(n - 1);
  if (!std::isfinite(dt) || !(dt > 0.0)) return 0.0;
  for (size_t k = 0; k < n; ++k) {
    const double expected = t0 + static_cast<double>(k) * dt;
    if (!std::isfinite(times[k]) || std::fabs(times[k] - expected) > 1e-3 * dt) return 0.0;
  }
  const double fps = 1.0 / dt;
  const double rounded = std::round(fps);
  return std::fabs(fps - rounded) < 1e-3 ? rounded : fps;
}

Status read_floats_at(const InputFile& file, uint64_t offset, std::span<float> out, std::endian order) {
  std::span<uint8_t> bytes(reinterpret_cast<uint8_t*>(out.data()), out.size_bytes());
  MESHSEQ_RETURN_IF_ERROR(file.read_at(offset, bytes));
  if (order != std::endian::native) {
    // Swapped as integers: a swapped float may be a signalling NaN pattern.
    for (size_t i = 0; i < out.size(); ++i) {
      uint32_t u;
      std::memcpy(&u, bytes.data() + 4 * i, 4);
      u = byteswap_value(u);
      std::memcpy(bytes.data() + 4 * i, &u, 4);
    }
  }
  return {};
}

Status write_floats(AtomicOutput& out, std::span<const float> values, std::endian order,
                    std::vector<uint8_t>* scratch) {
  if (order == std::endian::native) return out.write(values.data(), values.size_bytes());
  scratch->resize(values.size_bytes());
  for (size_t i = 0; i < values.size(); ++i) {
    uint32_t u;
    std::memcpy(&u, &values[i], 4);
    u = byteswap_value(u);
    std::memcpy(scratch->data() + 4 * i, &u, 4);
  }
  return out.write(*scratch);
}

Status PointCacheSource::read_frame(uint32_t index, std::span<float> xyz) {
  const uint64_t offset = first_frame_offset_ + uint64_t{index} * xyz.size_bytes();
  return read_floats_at(file_, offset, xyz, order_).context(frame_location(index));
}

std::string PointCacheSource::frame_location(uint32_t index) const {
  return fmt::format("{}: frame {}", file_.path(), index);
}

Status PointCacheSink::write_frame(std::span<const float> xyz) {
  if (written_ >= info_.frame_count) {
    return InvalidArgument("{}: more than the {} frames announced", out_.path(), info_.frame_count);
  }
  if (xyz.size() != info_.floats_per_frame()) {
    return InvalidArgument("{}: frame of {} floats, need {}", out_.path(), xyz.size(), info_.floats_per_frame());
  }
  ++written_;
  return write_floats(out_, xyz, order_, &scratch_);
}

Status PointCacheSink::finish() {
  if (written_ != info_.frame_count) {
    return InvalidArgument("{}: {} frames written, the header promises {}", out_.path(), written_, info_.frame_count);
  }
  return out_.commit();
}

namespace {

// The checks shared by every format (formats.h, open_source()): done here
// once rather than in each reader.
class CheckedSource final : public FrameSource {
 public:
  CheckedSource(std::unique_ptr<FormatSource> inner, std::string name)
      : inner_(std::move(inner)), name_(std::move(name)) {}

  const SequenceInfo& info() const override { return inner_->info(); }
  const Connectivity* connectivity() const override { return inner_->connectivity(); }

  Status read_frame(uint32_t index, std::span<float> xyz) override {
    const SequenceInfo& info = inner_->info();
    if (index >= info.frame_count) {
      return InvalidArgument("{}: frame {} requested, the sequence has {} frames", inner_->frame_location(0), index,
                             info.frame_count);
    }
    if (xyz.size() != info.floats_per_frame()) {
      return InvalidArgument("{}: frame buffer of {} floats, need {}", inner_->frame_location(index), xyz.size(),
                             info.floats_per_frame());
    }
    MESHSEQ_RETURN_IF_ERROR(no_throw(name_, [&] { return inner_->read_frame(index, xyz); }));
    for (size_t i = 0; i < xyz.size(); ++i) {
      if (!std::isfinite(xyz[i])) {
        return Corrupt("{}: vertex {}: {} is {}", inner_->frame_location(index), i / 3, axis_name(i),
                       std::isnan(xyz[i]) ? "NaN" : "infinite");
      }
    }
    return {};
  }

 private:
  std::unique_ptr<FormatSource> inner_;
  std::string name_;
};

// Every sink open_sink() returns: no exception from a writer (the glTF
// writers keep every frame in memory) leaves write_frame() or finish().
class GuardedSink final : public FrameSink {
 public:
  GuardedSink(std::unique_ptr<FrameSink> inner, std::string path) : inner_(std::move(inner)), path_(std::move(path)) {}
  Status write_frame(std::span<const float> xyz) override {
    return no_throw(path_, [&] { return inner_->write_frame(xyz); });
  }
  Status finish() override {
    return no_throw(path_, [&] { return inner_->finish(); });
  }

 private:
  std::unique_ptr<FrameSink> inner_;
  std::string path_;
};

}  // namespace

StatusOr<std::unique_ptr<FrameSource>> make_checked_source(std::unique_ptr<FormatSource> inner,
                                                           const std::string& name) {
  const SequenceInfo& info = inner->info();
  if (info.frame_count == 0) return Corrupt("{}: empty sequence: no frames", name);
  if (info.vertex_count == 0) return Corrupt("{}: empty sequence: no vertices", name);
  if (const Connectivity* c = inner->connectivity()) {
    if (c->vertex_count != info.vertex_count) {
      return Internal("{}: connectivity of {} vertices for frames of {}", name, c->vertex_count, info.vertex_count);
    }
    MESHSEQ_RETURN_IF_ERROR(validate_connectivity(*c).context(name));
  }
  return std::unique_ptr<FrameSource>(std::make_unique<CheckedSource>(std::move(inner), name));
}

}  // namespace internal

const char* format_name(Format f) {
  switch (f) {
    case Format::kPc2:
      return "PC2";
    case Format::kMdd:
      return "MDD";
    case Format::kObjSequence:
      return "OBJ sequence";
    case Format::kObj:
      return "OBJ";
    case Format::kGltf:
      return "glTF";
    case Format::kGlb:
      return "GLB";
    case Format::kMsq:
      return "MSQ";
  }
  return "unknown";
}

StatusOr<Format> format_from_path(const std::string& path) {
  if (path.empty()) return InvalidArgument("empty path");
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (internal::is_frame_pattern(path)) {
    if (ext == ".obj") return Format::kObjSequence;
    return InvalidArgument("{}: a frame pattern must name .obj files (like frames/f_%04d.obj)", path);
  }
  if (ext == ".pc2") return Format::kPc2;
  if (ext == ".mdd") return Format::kMdd;
  if (ext == ".obj") return Format::kObj;
  if (ext == ".gltf") return Format::kGltf;
  if (ext == ".glb") return Format::kGlb;
  if (ext == ".msq") return Format::kMsq;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec) || path.back() == '/') return Format::kObjSequence;
  return InvalidArgument(
      "{}: cannot tell the format from the name (expected .pc2, .mdd, .obj, .gltf, .glb, .msq, "
      "a folder of .obj files, a new folder ending in /, or a pattern like frames/f_%04d.obj)",
      path);
}

namespace {

StatusOr<OpenedSource> open_source_unguarded(const std::string& path, const SourceOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(Format format, format_from_path(path));
  const bool cache = format == Format::kPc2 || format == Format::kMdd;
  if (!cache && !options.mesh_path.empty()) {
    internal::emit_note(
        options, fmt::format("--mesh {} ignored: {} input has its own faces", options.mesh_path, format_name(format)));
  }
  std::unique_ptr<internal::FormatSource> inner;
  switch (format) {
    case Format::kPc2: {
      MESHSEQ_ASSIGN_OR_RETURN(inner, internal::open_pc2_source(path, options));
      break;
    }
    case Format::kMdd: {
      MESHSEQ_ASSIGN_OR_RETURN(inner, internal::open_mdd_source(path, options));
      break;
    }
    case Format::kObj: {
      MESHSEQ_ASSIGN_OR_RETURN(inner, internal::open_obj_source(path, options));
      break;
    }
    case Format::kObjSequence: {
      MESHSEQ_ASSIGN_OR_RETURN(inner, internal::open_obj_sequence_source(path, options));
      break;
    }
    case Format::kGltf:
    case Format::kGlb: {
      MESHSEQ_ASSIGN_OR_RETURN(inner, internal::open_gltf_source(path, format == Format::kGlb, options));
      break;
    }
    case Format::kMsq: {
      MESHSEQ_ASSIGN_OR_RETURN(inner, internal::open_msq_source(path));
      break;
    }
  }
  OpenedSource opened;
  opened.format = format;
  opened.input_bytes = inner->input_bytes();
  MESHSEQ_ASSIGN_OR_RETURN(opened.source, internal::make_checked_source(std::move(inner), path));
  return opened;
}

StatusOr<std::unique_ptr<FrameSink>> open_sink_unguarded(const std::string& path, const SequenceInfo& info,
                                                         const Connectivity* connectivity, const SinkOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(Format format, format_from_path(path));
  if (info.frame_count == 0 || info.vertex_count == 0) {
    return InvalidArgument("{}: nothing to write: {} frames of {} vertices", path, info.frame_count, info.vertex_count);
  }
  if (connectivity && connectivity->vertex_count != info.vertex_count) {
    return InvalidArgument("{}: connectivity of {} vertices for frames of {}", path, connectivity->vertex_count,
                           info.vertex_count);
  }
  switch (format) {
    case Format::kPc2:
      return internal::open_pc2_sink(path, info, options);
    case Format::kMdd:
      return internal::open_mdd_sink(path, info, options);
    case Format::kObj:
      return internal::open_obj_sink(path, info, connectivity, options);
    case Format::kObjSequence:
      return internal::open_obj_sequence_sink(path, info, connectivity, options);
    case Format::kGltf:
    case Format::kGlb:
      return internal::open_gltf_sink(path, format == Format::kGlb, info, connectivity, options);
    case Format::kMsq:
      return internal::msq_sink_refused(path);
  }
  return Internal("{}: unhandled format", path);
}

}  // namespace

StatusOr<OpenedSource> open_source_described(const std::string& path, const SourceOptions& options) {
  return no_throw(path, [&] { return open_source_unguarded(path, options); });
}

StatusOr<std::unique_ptr<FrameSource>> open_source(const std::string& path, const SourceOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(OpenedSource opened, open_source_described(path, options));
  return std::move(opened.source);
}

StatusOr<std::unique_ptr<FrameSink>> open_sink(const std::string& path, const SequenceInfo& info,
                                               const Connectivity* connectivity, const SinkOptions& options) {
  return no_throw(path, [&]() -> StatusOr<std::unique_ptr<FrameSink>> {
    MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<FrameSink> sink, open_sink_unguarded(path, info, connectivity, options));
    return std::unique_ptr<FrameSink>(std::make_unique<internal::GuardedSink>(std::move(sink), path));
  });
}

Status check_sink_path(const std::string& path, const SinkOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(Format format, format_from_path(path));
  if (format == Format::kObjSequence) {
    return internal::check_obj_sequence_sink_path(path, options);
  }
  return check_output_path(path, options.overwrite);
}

}  // namespace meshseq::io
