// Fuzz target: the C API's decoder (meshseq/meshseq_c.h), differentially
// against the C++ Decoder it wraps: the same bytes must open or fail alike
// (same code, same message), give the same header and faces, and decode to
// the same bits GOF by GOF; every failure is a status with one line.
#include <cmath>
#include <cstring>

#include "fuzz_common.h"
#include "fuzz_targets.h"
#include "meshseq/meshseq.h"
#include "meshseq/meshseq_c.h"

namespace meshseq::fuzz {
namespace {

// The msq_decoder target's limits (scaled down so that -malloc_limit_mb
// catches an allocation the limits do not bound).
constexpr uint32_t kMaxVertices = 1u << 12;
constexpr uint32_t kMaxFrames = 1u << 16;
constexpr uint64_t kMaxGofBytes = uint64_t{16} << 20;
constexpr uint64_t kMaxVertexFrames = uint64_t{1} << 20;  // decoded per input at most

void check_c_failure(msq_status s, const Status& expected) {
  FUZZ_CHECK(s == static_cast<msq_status>(expected.code()), "C API {} ({}), C++ {}", msq_status_name(s),
             msq_last_error(), expected.message());
  FUZZ_CHECK(expected.message() == msq_last_error(), "C API message '{}', C++ '{}'", msq_last_error(),
             expected.message());
  check_failure(expected);
}

}  // namespace

int c_api(const uint8_t* data, size_t size) {
  DecodeOptions limits;
  limits.threads = 1;
  limits.max_vertices = kMaxVertices;
  limits.max_frames = kMaxFrames;
  limits.max_gof_bytes = kMaxGofBytes;
  auto cpp = Decoder::open(std::span<const uint8_t>(data, size), limits, "fuzz.msq");

  msq_decode_options options;
  msq_decode_options_init(&options);
  options.threads = 1;
  options.max_vertices = kMaxVertices;
  options.max_frames = kMaxFrames;
  options.max_gof_bytes = kMaxGofBytes;
  options.copy_input = static_cast<int>(size % 2);  // both ways of holding the input
  ::msq_decoder* d = nullptr;                       // (msq_decoder alone names the fuzz target here)
  const msq_status opened = msq_decoder_open(data, size, &options, "fuzz.msq", &d);
  if (!cpp.ok()) {
    FUZZ_CHECK(d == nullptr, "a failed open gave a decoder");
    check_c_failure(opened, cpp.status());
    return 0;
  }
  FUZZ_CHECK(opened == MSQ_OK && d != nullptr, "C API open failed ({}) where C++ opened", msq_last_error());

  msq_header h{};
  FUZZ_CHECK(msq_decoder_header(d, &h) == MSQ_OK, "header: {}", msq_last_error());
  const Header& ch = cpp->header();
  FUZZ_CHECK(h.frame_count == ch.frame_count && h.vertex_count == ch.vertex_count && h.face_count == ch.face_count &&
                 h.gof_size == ch.gof_size && h.gof_count == ch.gof_count && h.levels == ch.levels,
             "headers differ");
  const uint32_t* faces = nullptr;
  uint32_t face_count = 0;
  FUZZ_CHECK(msq_decoder_faces(d, &faces, &face_count) == MSQ_OK, "faces: {}", msq_last_error());
  FUZZ_CHECK(face_count == cpp->faces().size() &&
                 (face_count == 0 || std::memcmp(faces, cpp->faces().data(), face_count * 12u) == 0),
             "faces differ");

  uint64_t budget = kMaxVertexFrames;
  for (uint32_t g = 0; g < h.gof_count; ++g) {
    const uint64_t cost = uint64_t{h.gof_size} * h.vertex_count;
    if (budget < cost) break;
    budget -= cost;
    const float* p = nullptr;
    uint32_t first = 0, n = 0;
    const msq_status s = msq_decoder_decode_gof(d, g, &p, &first, &n);
    auto expected = cpp->decode_gof(g);
    if (!expected.ok()) {
      check_c_failure(s, expected.status());
      continue;
    }
    FUZZ_CHECK(s == MSQ_OK, "GOF {}: C API failed ({}) where C++ decoded", g, msq_last_error());
    FUZZ_CHECK(first == g * h.gof_size && size_t{n} * h.vertex_count * 3 == expected->size(), "GOF {} of {} frames", g,
               n);
    FUZZ_CHECK(std::memcmp(p, expected->data(), expected->size_bytes()) == 0, "GOF {} decodes differently", g);
  }
  // A frame into the caller's buffer, and the sizes it refuses.
  std::vector<float> xyz(3 * size_t{h.vertex_count});
  const msq_status s = msq_decoder_read_frame(d, h.frame_count - 1, xyz.data(), xyz.size());
  if (s == MSQ_OK) {
    for (float v : xyz) FUZZ_CHECK(std::isfinite(v), "a coordinate is {}", v);
  } else {
    FUZZ_CHECK(s != MSQ_INVALID_ARGUMENT && s != MSQ_INTERNAL && msq_last_error()[0] != '\0', "read_frame: {} {}",
               msq_status_name(s), msq_last_error());
  }
  FUZZ_CHECK(msq_decoder_read_frame(d, 0, xyz.data(), xyz.size() + 1) == MSQ_INVALID_ARGUMENT, "size not checked");
  FUZZ_CHECK(msq_decoder_read_frame(d, h.frame_count, xyz.data(), xyz.size()) == MSQ_INVALID_ARGUMENT,
             "frame range not checked");
  msq_decoder_close(d);
  return 0;
}

}  // namespace meshseq::fuzz
