// The C API of the WASM decoder: what web/msq.js calls. Compiled only in the
// WASM build (scripts/build_wasm.sh), on top of the decoder-only library
// meshseq_dec; the native tool never links it.
//
// Ownership: msq_open() takes a buffer the caller allocated with malloc()
// (the JavaScript module copies the file into the WASM heap) and owns it from
// then on, also on failure. A handle is freed with msq_close().
//
// Errors: functions that can fail return 0 / nullptr and leave one line in
// msq_last_error() (the library's message: "file.msq: GOF 3: ...").
// Safe for untrusted input: the decoder checks every count and CRC.
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "meshseq/meshseq.h"

namespace {

using meshseq::Decoder;

struct Handle {
  uint8_t* bytes = nullptr;  // owned (malloc'd by the caller)
  uint32_t size = 0;
  std::optional<Decoder> decoder;
  std::span<const float> gof;  // the frames of the GOF decoded last
  ~Handle() {
    decoder.reset();  // it reads `bytes` through its source: free them last
    std::free(bytes);
  }
};

std::string& last_error() {
  static std::string message;
  return message;
}

}  // namespace

extern "C" {

// The message of the last failure ("" when none).
const char* msq_last_error() { return last_error().c_str(); }

// Opens a .msq held in `bytes` (size bytes, malloc'd; ownership passes to the
// handle, also when this fails). Reads the header, the connectivity and the
// index; no GOF is decoded yet. Returns nullptr on failure.
Handle* msq_open(uint8_t* bytes, uint32_t size, const char* name) {
  auto h = std::make_unique<Handle>();
  h->bytes = bytes;
  h->size = size;
  // WASM memory is at most 4 GB (build_wasm.sh) and this build has no C++
  // exceptions, so an allocation that fails cannot become a Status: the
  // limits keep what a hostile header can ask for well inside it (the
  // native default allows a 4 GB GOF).
  meshseq::DecodeOptions limits;
  limits.max_gof_bytes = uint64_t{1} << 30;
  limits.max_vertices = 1u << 24;
  auto decoder = Decoder::open(std::span<const uint8_t>(bytes, size), limits, name != nullptr ? name : "input.msq");
  if (!decoder.ok()) {
    last_error() = decoder.status().message();
    return nullptr;
  }
  h->decoder.emplace(std::move(*decoder));
  last_error().clear();
  return h.release();
}

void msq_close(Handle* h) { delete h; }

// Header fields (docs/FORMAT.md, `H` chunk).
uint32_t msq_frame_count(const Handle* h) { return h->decoder->header().frame_count; }
uint32_t msq_vertex_count(const Handle* h) { return h->decoder->header().vertex_count; }
uint32_t msq_face_count(const Handle* h) { return h->decoder->header().face_count; }
double msq_frame_rate(const Handle* h) { return h->decoder->header().frame_rate; }
double msq_start_time(const Handle* h) { return h->decoder->header().start_time; }
uint32_t msq_gof_size(const Handle* h) { return h->decoder->header().gof_size; }
uint32_t msq_gof_count(const Handle* h) { return h->decoder->header().gof_count; }
uint32_t msq_levels(const Handle* h) { return h->decoder->header().levels; }
uint32_t msq_clusters(const Handle* h) { return h->decoder->header().clusters; }
uint32_t msq_profile(const Handle* h) { return static_cast<uint32_t>(h->decoder->header().profile); }
uint32_t msq_compensation(const Handle* h) { return h->decoder->header().compensation ? 1 : 0; }
float msq_bbox_diagonal(const Handle* h) { return h->decoder->header().bbox_diagonal; }

// The triangles, 3 x face_count vertex indices (valid until msq_close).
const uint32_t* msq_faces(const Handle* h) {
  const std::span<const meshseq::Triangle> faces = h->decoder->faces();
  static_assert(sizeof(meshseq::Triangle) == 3 * sizeof(uint32_t));
  return faces.empty() ? nullptr : faces.front().data();
}

// Decodes GOF g (frames [g T, min((g + 1) T, F))) and returns its positions:
// frames x vertices x 3 floats, valid until the next msq_decode_gof or
// msq_close. nullptr on failure (g out of range, corrupt chunk).
const float* msq_decode_gof(Handle* h, uint32_t g) {
  if (g >= h->decoder->header().gof_count) {
    last_error() = "GOF " + std::to_string(g) + " out of range";
    return nullptr;
  }
  auto frames = h->decoder->decode_gof(g);
  if (!frames.ok()) {
    last_error() = frames.status().message();
    return nullptr;
  }
  h->gof = *frames;
  return h->gof.data();
}

// The frame count of the GOF msq_decode_gof returned last.
uint32_t msq_gof_frames(const Handle* h) {
  const size_t per_frame = 3 * static_cast<size_t>(h->decoder->header().vertex_count);
  return static_cast<uint32_t>(h->gof.size() / per_frame);
}

}  // extern "C"
