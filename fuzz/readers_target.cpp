// Fuzz targets: the readers of every input format, through the public entry
// point io::open_source() (which adds the checks shared by every format) on
// a temporary file holding the input.
#include <cmath>

#include "fuzz_common.h"
#include "fuzz_targets.h"
#include "meshseq/io/formats.h"

namespace meshseq::fuzz {
namespace {

// Frames read per input at most (first and last ones), and vertex-frames.
constexpr uint32_t kMaxFrames = 64;
constexpr uint64_t kMaxVertexFrames = uint64_t{1} << 21;

void read_as(const std::string& name, std::span<const uint8_t> bytes) {
  const std::string path = write_temp_file(name, bytes);
  io::SourceOptions options;
  options.note = [](const std::string& note) {
    FUZZ_CHECK(!note.empty() && note.find('\n') == std::string::npos, "bad note: {}", note);
  };
  auto opened = io::open_source_described(path, options);
  if (!opened.ok()) {
    check_failure(opened.status());
    return;
  }
  FrameSource& src = *opened->source;
  const SequenceInfo info = src.info();
  FUZZ_CHECK(info.frame_count > 0 && info.vertex_count > 0, "empty sequence accepted");
  if (const Connectivity* c = src.connectivity()) {
    FUZZ_CHECK(c->vertex_count == info.vertex_count, "connectivity of {} vertices", c->vertex_count);
    FUZZ_CHECK(validate_connectivity(*c).ok(), "face index out of range");
  }
  FUZZ_CHECK(std::isfinite(info.frame_rate) && info.frame_rate >= 0, "frame rate {}", info.frame_rate);
  FUZZ_CHECK(std::isfinite(info.start_time), "start time {}", info.start_time);
  std::vector<float> xyz(info.floats_per_frame());
  uint64_t budget = kMaxVertexFrames;
  for (uint32_t i = 0; i < std::min(info.frame_count, kMaxFrames); ++i) {
    const uint32_t k = i < kMaxFrames / 2 ? i : info.frame_count - 1 - (i - kMaxFrames / 2);
    if (budget < info.vertex_count) break;
    budget -= info.vertex_count;
    Status s = src.read_frame(k, xyz);
    if (!s.ok()) {
      check_failure(s);
      FUZZ_CHECK(s.code() != StatusCode::kInvalidArgument, "frame {} refused: {}", k, s.message());
      continue;
    }
    for (float x : xyz) FUZZ_CHECK(std::isfinite(x), "frame {} holds {}", k, x);
  }
  // The frame after the last is refused, not read.
  Status past = src.read_frame(info.frame_count, xyz);
  FUZZ_CHECK(!past.ok(), "frame {} of {} read", info.frame_count, info.frame_count);
  check_failure(past);
}

}  // namespace

int pc2_reader(const uint8_t* data, size_t size) {
  read_as("fuzz.pc2", {data, size});
  return 0;
}

int mdd_reader(const uint8_t* data, size_t size) {
  read_as("fuzz.mdd", {data, size});
  return 0;
}

int obj_reader(const uint8_t* data, size_t size) {
  read_as("fuzz.obj", {data, size});
  return 0;
}

int gltf_reader(const uint8_t* data, size_t size) {
  const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  read_as(glb ? "fuzz.glb" : "fuzz.gltf", {data, size});
  return 0;
}

}  // namespace meshseq::fuzz
