// The sequence model: one triangle list (the connectivity, fixed for the
// whole animation) plus F frames of V float32 positions.
//
// Frames flow through FrameSource and FrameSink so that nothing needs the
// whole animation in memory: a source hands out frame k on request (readers
// of seekable formats load only that frame), a sink takes frames in order.
// Positions are interleaved: frame[3 * i + c] is coordinate c (x, y, z) of
// vertex i. Vertex order is the file's order, kept exactly everywhere.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "meshseq/core/status.h"

namespace meshseq {

using Triangle = std::array<uint32_t, 3>;

struct Connectivity {
  uint32_t vertex_count = 0;
  std::vector<Triangle> triangles;

  bool operator==(const Connectivity&) const = default;
};

// Checks every index against vertex_count; names the first bad face.
Status validate_connectivity(const Connectivity& c);

// Whether two triangle lists hold the same faces: the same multiset, each
// face compared up to rotation ((b, c, a) is (a, b, c), orientation kept).
// Face order is free: the Touma-Gotsman coder returns faces in its order.
bool same_faces(const Connectivity& a, const Connectivity& b);

struct SequenceInfo {
  uint32_t frame_count = 0;
  uint32_t vertex_count = 0;
  // Frames per second where the format stores one, else 0.
  double frame_rate = 0.0;
  // Time of the first frame in frames (PC2 startFrame) or seconds (MDD), as
  // stored; kept so that conversions between formats preserve it.
  double start_time = 0.0;

  size_t floats_per_frame() const { return static_cast<size_t>(vertex_count) * 3; }
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  virtual const SequenceInfo& info() const = 0;
  // The connectivity, or nullptr for point caches read without --mesh.
  virtual const Connectivity* connectivity() const = 0;
  // Fills `xyz` (3 * vertex_count floats) with frame `index` < frame_count.
  // Sources are random access; reading in increasing order is the fast path.
  virtual Status read_frame(uint32_t index, std::span<float> xyz) = 0;
  // Sources that make frames in blocks (the .msq decoder: a GOF at a time)
  // hand a block out without copying it: the frames of the block that holds
  // frame `index`, back to back, from frame *first on; valid until the next
  // call on the source. Without blocks (the default) an empty span, and
  // copy_frames() reads frame by frame.
  virtual StatusOr<std::span<const float>> read_block(uint32_t /*index*/, uint32_t* /*first*/) {
    return std::span<const float>();
  }
};

class FrameSink {
 public:
  virtual ~FrameSink() = default;

  // Takes the next frame (3 * vertex_count floats), in order.
  virtual Status write_frame(std::span<const float> xyz) = 0;
  // Completes the output: after an ok finish() the output exists at its
  // path, complete. A sink destroyed without finish() leaves no trace and
  // leaves any previous file at that path untouched.
  virtual Status finish() = 0;
};

// A sink that keeps every frame written to it in memory, back to back
// (tests, the fuzz targets, callers that want the frames).
class MemorySink final : public FrameSink {
 public:
  Status write_frame(std::span<const float> xyz) override {
    frames.insert(frames.end(), xyz.begin(), xyz.end());
    return {};
  }
  Status finish() override {
    finished = true;
    return {};
  }
  std::vector<float> frames;
  bool finished = false;
};

// An in-memory sequence (tests, the generated sample, small inputs) that is
// also a FrameSource.
struct Sequence {
  SequenceInfo info;
  Connectivity connectivity;
  bool has_connectivity = true;
  std::vector<float> positions;  // frame_count * vertex_count * 3

  std::span<float> frame(uint32_t k) {
    return {positions.data() + info.floats_per_frame() * k, info.floats_per_frame()};
  }
  std::span<const float> frame(uint32_t k) const {
    return {positions.data() + info.floats_per_frame() * k, info.floats_per_frame()};
  }
};

// A FrameSource view of a Sequence (which must outlive it).
std::unique_ptr<FrameSource> make_memory_source(const Sequence& sequence);

// Reads every frame of `source` into memory.
StatusOr<Sequence> read_all(FrameSource& source);

// Copies every frame of `source` to `sink` in order, then finishes the sink.
Status copy_frames(FrameSource& source, FrameSink& sink);

}  // namespace meshseq
