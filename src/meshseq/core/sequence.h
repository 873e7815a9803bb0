// The sequence model: one triangle list (the connectivity, fixed for the
// whole animation) plus F frames of V float32 positions. Connectivity,
// SequenceInfo, FrameSource and FrameSink are public (meshseq/meshseq.h);
// this adds what the library does with them.
//
// Frames flow through FrameSource and FrameSink so that nothing needs the
// whole animation in memory: a source hands out frame k on request (readers
// of seekable formats load only that frame), a sink takes frames in order.
// Vertex order is the file's order, kept exactly everywhere. A sink's
// output exists at its path only after an ok finish(); a sink destroyed
// without it leaves no trace and any previous file at that path untouched.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "meshseq/core/status.h"
#include "meshseq/meshseq.h"

namespace meshseq {

// Checks every index against vertex_count; names the first bad face.
Status validate_connectivity(const Connectivity& c);

// Whether two triangle lists hold the same faces: the same multiset, each
// face compared up to rotation ((b, c, a) is (a, b, c), orientation kept).
// Face order is free: the Touma-Gotsman coder returns faces in its order.
bool same_faces(const Connectivity& a, const Connectivity& b);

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
