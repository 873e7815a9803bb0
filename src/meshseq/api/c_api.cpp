// The C API (meshseq/meshseq_c.h): errors, versions and the decoder. Part of
// the decoder-only library, so the WASM module (web/msq.js) calls exactly
// this; the encoder's function is in c_api_encode.cpp.
#include <cstdlib>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "meshseq/api/c_api_internal.h"

// The codes are the C++ API's, value for value.
static_assert(MSQ_OK == static_cast<int>(meshseq::StatusCode::kOk));
static_assert(MSQ_INVALID_ARGUMENT == static_cast<int>(meshseq::StatusCode::kInvalidArgument));
static_assert(MSQ_IO_ERROR == static_cast<int>(meshseq::StatusCode::kIoError));
static_assert(MSQ_CORRUPT == static_cast<int>(meshseq::StatusCode::kCorrupt));
static_assert(MSQ_TRUNCATED == static_cast<int>(meshseq::StatusCode::kTruncated));
static_assert(MSQ_UNSUPPORTED == static_cast<int>(meshseq::StatusCode::kUnsupported));
static_assert(MSQ_LIMIT_EXCEEDED == static_cast<int>(meshseq::StatusCode::kLimitExceeded));
static_assert(MSQ_OUT_OF_MEMORY == static_cast<int>(meshseq::StatusCode::kOutOfMemory));
static_assert(MSQ_INTERNAL == static_cast<int>(meshseq::StatusCode::kInternal));
static_assert(MSQ_PROFILE_DEFAULT == static_cast<int>(meshseq::Profile::kDefault));
static_assert(MSQ_PROFILE_PAPER == static_cast<int>(meshseq::Profile::kPaper));
// msq_decoder_faces hands out the triangles as a flat index array.
static_assert(sizeof(meshseq::Triangle) == 3 * sizeof(uint32_t));

struct msq_decoder {
  std::vector<uint8_t> copy;  // the input, when copy_input
  std::optional<meshseq::Decoder> decoder;
};

namespace meshseq::c_api {
namespace {

thread_local std::string t_last_error;

}  // namespace

msq_status set_error(msq_status code, const std::string& message) noexcept {
  try {
    t_last_error = message;
  } catch (...) {
    t_last_error.clear();  // no memory for the message: the code still tells
  }
  return code;
}

msq_status set_error(msq_status code, const char* function, const char* what) noexcept {
  try {
    t_last_error = function;
    t_last_error += ": ";
    t_last_error += what;
  } catch (...) {
    t_last_error.clear();
  }
  return code;
}

msq_status report(const Status& status) noexcept {
  if (status.ok()) return ok();
  return set_error(static_cast<msq_status>(status.code()), status.message());
}

}  // namespace meshseq::c_api

using meshseq::c_api::guarded;
using meshseq::c_api::invalid;
using meshseq::c_api::ok;

extern "C" {

const char* msq_status_name(int status) {
  if (status < MSQ_OK || status > MSQ_INTERNAL) return "unknown";
  return meshseq::status_code_name(static_cast<meshseq::StatusCode>(status));
}

const char* msq_last_error(void) { return meshseq::c_api::t_last_error.c_str(); }

const char* msq_version(void) { return MESHSEQ_VERSION_STRING; }

void msq_free(void* memory) { std::free(memory); }

void msq_decode_options_init(msq_decode_options* options) {
  if (options == nullptr) return;
  const meshseq::DecodeOptions d;
  options->threads = d.threads;
  options->max_vertices = d.max_vertices;
  options->max_frames = d.max_frames;
  options->max_gof_bytes = d.max_gof_bytes;
  options->copy_input = 0;
}

msq_status msq_decoder_open(const uint8_t* data, size_t size, const msq_decode_options* options, const char* name,
                            msq_decoder** out) {
  constexpr const char* kFn = "msq_decoder_open";
  return guarded(kFn, [&]() -> msq_status {
    if (out == nullptr) return invalid(kFn, "out is NULL");
    if (data == nullptr && size != 0) return invalid(kFn, "data is NULL");
    msq_decode_options o;
    msq_decode_options_init(&o);
    if (options != nullptr) o = *options;
    meshseq::DecodeOptions limits;
    limits.threads = o.threads;
    limits.max_vertices = o.max_vertices;
    limits.max_frames = o.max_frames;
    limits.max_gof_bytes = o.max_gof_bytes;
    auto handle = std::make_unique<msq_decoder>();
    std::span<const uint8_t> bytes(data, data == nullptr ? 0 : size);
    if (o.copy_input != 0) {
      handle->copy.assign(bytes.begin(), bytes.end());
      bytes = handle->copy;
    }
    auto decoder = meshseq::Decoder::open(bytes, limits, name != nullptr ? name : "memory");
    if (!decoder.ok()) return meshseq::c_api::report(decoder.status());
    handle->decoder.emplace(std::move(*decoder));
    *out = handle.release();
    return ok();
  });
}

void msq_decoder_close(msq_decoder* decoder) { delete decoder; }

msq_status msq_decoder_header(const msq_decoder* decoder, msq_header* out) {
  constexpr const char* kFn = "msq_decoder_header";
  return guarded(kFn, [&]() -> msq_status {
    if (decoder == nullptr) return invalid(kFn, "decoder is NULL");
    if (out == nullptr) return invalid(kFn, "out is NULL");
    const meshseq::Header& h = decoder->decoder->header();
    msq_header c{};
    c.format_version = h.format_version;
    c.frame_count = h.frame_count;
    c.vertex_count = h.vertex_count;
    c.face_count = h.face_count;
    c.gof_size = h.gof_size;
    c.gof_count = h.gof_count;
    c.levels = h.levels;
    c.clusters = h.clusters;
    c.profile = static_cast<msq_profile>(h.profile);
    c.compensation = h.compensation ? 1 : 0;
    c.frame_rate = h.frame_rate;
    c.start_time = h.start_time;
    c.bbox_diagonal = h.bbox_diagonal;
    *out = c;
    return ok();
  });
}

msq_status msq_decoder_faces(const msq_decoder* decoder, const uint32_t** faces, uint32_t* face_count) {
  constexpr const char* kFn = "msq_decoder_faces";
  return guarded(kFn, [&]() -> msq_status {
    if (decoder == nullptr) return invalid(kFn, "decoder is NULL");
    if (faces == nullptr || face_count == nullptr) return invalid(kFn, "faces or face_count is NULL");
    const std::span<const meshseq::Triangle> t = decoder->decoder->faces();
    *faces = t.empty() ? nullptr : t.front().data();
    *face_count = static_cast<uint32_t>(t.size());
    return ok();
  });
}

msq_status msq_decoder_decode_gof(msq_decoder* decoder, uint32_t gof, const float** positions, uint32_t* first_frame,
                                  uint32_t* frame_count) {
  constexpr const char* kFn = "msq_decoder_decode_gof";
  return guarded(kFn, [&]() -> msq_status {
    if (decoder == nullptr) return invalid(kFn, "decoder is NULL");
    if (positions == nullptr || first_frame == nullptr || frame_count == nullptr) {
      return invalid(kFn, "positions, first_frame or frame_count is NULL");
    }
    const meshseq::Header& h = decoder->decoder->header();
    if (gof >= h.gof_count) {
      return invalid(kFn, "GOF " + std::to_string(gof) + " of " + std::to_string(h.gof_count));
    }
    auto frames = decoder->decoder->decode_gof(gof);
    if (!frames.ok()) return meshseq::c_api::report(frames.status());
    const size_t per_frame = 3 * size_t{h.vertex_count};
    *positions = frames->data();
    *first_frame = gof * h.gof_size;
    *frame_count = static_cast<uint32_t>(frames->size() / per_frame);
    return ok();
  });
}

msq_status msq_decoder_read_frame(msq_decoder* decoder, uint32_t frame, float* xyz, size_t float_count) {
  constexpr const char* kFn = "msq_decoder_read_frame";
  return guarded(kFn, [&]() -> msq_status {
    if (decoder == nullptr) return invalid(kFn, "decoder is NULL");
    if (xyz == nullptr) return invalid(kFn, "xyz is NULL");
    const meshseq::Header& h = decoder->decoder->header();
    if (frame >= h.frame_count) {
      return invalid(kFn, "frame " + std::to_string(frame) + " of " + std::to_string(h.frame_count));
    }
    const size_t need = 3 * size_t{h.vertex_count};
    if (float_count != need) {
      return invalid(kFn, "xyz holds " + std::to_string(float_count) + " floats, a frame " + std::to_string(need));
    }
    return meshseq::c_api::report(decoder->decoder->read_frame(frame, std::span<float>(xyz, need)));
  });
}

}  // extern "C"
