// Pieces shared by the readers and writers of src/meshseq/io (not part of the
// public API: include meshseq/io/formats.h).
#pragma once

#include <bit>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "meshseq/core/file.h"
#include "meshseq/core/sequence.h"
#include "meshseq/io/formats.h"

namespace meshseq::io::internal {

// What every reader implements on top of FrameSource, for the checker that
// open_source() wraps around it.
class FormatSource : public FrameSource {
 public:
  // Where frame `index` comes from, as an error prefix: "a.pc2: frame 12" or
  // "frames/cow_0013.obj (frame 12)".
  virtual std::string frame_location(uint32_t index) const = 0;
  // Total bytes of the files making up the input.
  virtual uint64_t input_bytes() const = 0;
};

// The checker of formats.h (empty sequences, face indices, NaN/inf). `name`
// prefixes the errors found at open.
StatusOr<std::unique_ptr<FrameSource>> make_checked_source(std::unique_ptr<FormatSource> inner,
                                                           const std::string& name);

void emit_note(const SourceOptions& options, const std::string& message);

// a * b, or nullopt when it overflows 64 bits.
std::optional<uint64_t> checked_mul(uint64_t a, uint64_t b);

// The connectivity of a point cache from options.mesh_path (nullopt when
// there is none). `cache_path` and `vertex_count` are the cache's, for the
// mismatch message.
StatusOr<std::optional<Connectivity>> load_mesh_connectivity(const SourceOptions& options, uint32_t vertex_count,
                                                             const std::string& cache_path);

// The note for OBJ polygons split into triangles.
std::string polygons_note(const std::string& path, uint64_t polygons);

// Float arrays stored in a given byte order (PC2: little, MDD: big endian).
Status read_floats_at(const InputFile& file, uint64_t offset, std::span<float> out, std::endian order);
Status write_floats(AtomicOutput& out, std::span<const float> values, std::endian order, std::vector<uint8_t>* scratch);

// A point cache (PC2, MDD): frames of float32 x y z stored back to back in
// one byte order from `first_frame_offset`; read_frame() preads one frame.
class PointCacheSource final : public FormatSource {
 public:
  PointCacheSource(InputFile file, SequenceInfo info, uint64_t first_frame_offset, std::endian order,
                   std::optional<Connectivity> connectivity)
      : file_(std::move(file)),
        info_(info),
        first_frame_offset_(first_frame_offset),
        order_(order),
        connectivity_(std::move(connectivity)) {}

  const SequenceInfo& info() const override { return info_; }
  const Connectivity* connectivity() const override { return connectivity_ ? &*connectivity_ : nullptr; }
  Status read_frame(uint32_t index, std::span<float> xyz) override;
  std::string frame_location(uint32_t index) const override;
  uint64_t input_bytes() const override { return file_.size(); }

 private:
  InputFile file_;
  SequenceInfo info_;
  uint64_t first_frame_offset_;
  std::endian order_;
  std::optional<Connectivity> connectivity_;
};

// The frames of a point cache after its header (which the opener wrote):
// exactly info.frame_count frames of info.floats_per_frame() floats.
class PointCacheSink final : public FrameSink {
 public:
  PointCacheSink(AtomicOutput out, const SequenceInfo& info, std::endian order)
      : out_(std::move(out)), info_(info), order_(order) {}
  Status write_frame(std::span<const float> xyz) override;
  Status finish() override;

 private:
  AtomicOutput out_;
  SequenceInfo info_;
  std::endian order_;
  uint32_t written_ = 0;
  std::vector<uint8_t> scratch_;
};

// Readers.
StatusOr<std::unique_ptr<FormatSource>> open_pc2_source(const std::string& path, const SourceOptions& options);
StatusOr<std::unique_ptr<FormatSource>> open_mdd_source(const std::string& path, const SourceOptions& options);
StatusOr<std::unique_ptr<FormatSource>> open_obj_source(const std::string& path, const SourceOptions& options);
StatusOr<std::unique_ptr<FormatSource>> open_obj_sequence_source(const std::string& path, const SourceOptions& options);
StatusOr<std::unique_ptr<FormatSource>> open_gltf_source(const std::string& path, bool binary,
                                                         const SourceOptions& options);

// Writers. `connectivity` may be nullptr (the OBJ and glTF writers refuse).
StatusOr<std::unique_ptr<FrameSink>> open_pc2_sink(const std::string& path, const SequenceInfo& info,
                                                   const SinkOptions& options);
StatusOr<std::unique_ptr<FrameSink>> open_mdd_sink(const std::string& path, const SequenceInfo& info,
                                                   const SinkOptions& options);
StatusOr<std::unique_ptr<FrameSink>> open_obj_sink(const std::string& path, const SequenceInfo& info,
                                                   const Connectivity* connectivity, const SinkOptions& options);
StatusOr<std::unique_ptr<FrameSink>> open_obj_sequence_sink(const std::string& path, const SequenceInfo& info,
                                                            const Connectivity* connectivity,
                                                            const SinkOptions& options);
StatusOr<std::unique_ptr<FrameSink>> open_gltf_sink(const std::string& path, bool binary, const SequenceInfo& info,
                                                    const Connectivity* connectivity, const SinkOptions& options);

// True when `path` holds one printf integer conversion (%d, %4d, %04d) and
// so names an OBJ sequence by pattern.
bool is_frame_pattern(std::string_view path);

// The existing-output refusal of the OBJ sequence writer (see
// check_sink_path()).
Status check_obj_sequence_sink_path(const std::string& path, const SinkOptions& options);

// The one place where .msq meets io (msq.cpp): reading goes through the
// codec's decoder; writing is `meshseq encode`'s.
StatusOr<std::unique_ptr<FormatSource>> open_msq_source(const std::string& path);
Status msq_sink_refused(const std::string& path);

// Frame rate (fps) of frame times in seconds when they are regular (equal
// steps within 0.1 %), else 0. Rates within 1e-3 of an integer are rounded
// to it (float times of 1/25 s give 24.99999...).
double frame_rate_from_times(std::span<const float> times);

// Text form of an axis for messages.
inline char axis_name(size_t c) { return "xyz"[c % 3]; }

}  // namespace meshseq::io::internal
