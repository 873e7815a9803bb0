// The C API's encoder (meshseq/meshseq_c.h), in the full library only.
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "meshseq/api/c_api_internal.h"

namespace {

using meshseq::c_api::invalid;

// msq_encode_options as the C++ API's, or InvalidArgument naming the field.
meshseq::Status to_options(const msq_encode_options& c, meshseq::EncodeOptions* o) {
  using meshseq::Status;
  using meshseq::StatusCode;
  switch (c.profile) {
    case MSQ_PROFILE_DEFAULT:
      o->profile = meshseq::Profile::kDefault;
      break;
    case MSQ_PROFILE_PAPER:
      o->profile = meshseq::Profile::kPaper;
      break;
    default:
      return Status(StatusCode::kInvalidArgument, "profile " + std::to_string(c.profile) + " is not an msq_profile");
  }
  switch (c.rate_plan) {
    case MSQ_RATE_PLAN_AUTO:
      o->rate_plan = meshseq::RatePlan::kAuto;
      break;
    case MSQ_RATE_PLAN_SEQUENCE:
      o->rate_plan = meshseq::RatePlan::kSequence;
      break;
    case MSQ_RATE_PLAN_GOF:
      o->rate_plan = meshseq::RatePlan::kGof;
      break;
    default:
      return Status(StatusCode::kInvalidArgument,
                    "rate_plan " + std::to_string(c.rate_plan) + " is not an msq_rate_plan");
  }
  // 0 is "none"; anything else (negative, NaN included) is a target that
  // validate() checks.
  if (c.target_bpvf != 0.0) o->target_bpvf = c.target_bpvf;
  if (c.target_kg != 0.0) o->target_kg = c.target_kg;
  o->quality = c.quality;
  o->gof = c.gof;
  o->levels = c.levels;
  if (c.clusters != 0) o->clusters = c.clusters;
  o->compensation = c.compensation != 0;
  o->keep_vertex_order = c.keep_vertex_order != 0;
  o->keep_model = c.keep_model != 0;
  o->threads = c.threads;
  switch (c.transform) {
    case MSQ_TRANSFORM_AUTO:
      break;
    case MSQ_TRANSFORM_LIFTING:
      o->transform = meshseq::TemporalTransform::kLifting;
      break;
    case MSQ_TRANSFORM_KLT:
      o->transform = meshseq::TemporalTransform::kKlt;
      break;
    default:
      return Status(StatusCode::kInvalidArgument,
                    "transform " + std::to_string(c.transform) + " is not an msq_transform");
  }
  o->window = c.window;
  return meshseq::validate(*o);
}

}  // namespace

extern "C" {

void msq_encode_options_init(msq_encode_options* options) {
  if (options == nullptr) return;
  const meshseq::EncodeOptions d;
  options->profile = MSQ_PROFILE_DEFAULT;
  options->target_bpvf = 0.0;
  options->target_kg = 0.0;
  options->quality = d.quality;
  options->rate_plan = MSQ_RATE_PLAN_AUTO;
  options->gof = d.gof;
  options->levels = d.levels;
  options->clusters = 0;
  options->compensation = d.compensation ? 1 : 0;
  options->keep_vertex_order = d.keep_vertex_order ? 1 : 0;
  options->keep_model = d.keep_model ? 1 : 0;
  options->threads = d.threads;
  options->transform = MSQ_TRANSFORM_AUTO;
  options->window = d.window;
}

msq_status msq_encode(const msq_sequence_info* info, const float* positions, const uint32_t* faces, uint32_t face_count,
                      const msq_encode_options* options, uint8_t** out_data, size_t* out_size,
                      msq_encode_result* result) {
  constexpr const char* kFn = "msq_encode";
  return meshseq::c_api::guarded(kFn, [&]() -> msq_status {
    if (info == nullptr) return invalid(kFn, "info is NULL");
    if (positions == nullptr) return invalid(kFn, "positions is NULL");
    if (faces == nullptr && face_count != 0)
      return invalid(kFn, "faces is NULL with face_count " + std::to_string(face_count));
    if (out_data == nullptr || out_size == nullptr) return invalid(kFn, "out_data or out_size is NULL");
    msq_encode_options c;
    msq_encode_options_init(&c);
    if (options != nullptr) c = *options;
    meshseq::EncodeOptions o;
    if (meshseq::Status s = to_options(c, &o); !s.ok()) return meshseq::c_api::report(std::move(s).context(kFn));

    meshseq::SequenceInfo si;
    si.frame_count = info->frame_count;
    si.vertex_count = info->vertex_count;
    si.frame_rate = info->frame_rate;
    si.start_time = info->start_time;
    size_t floats = 0;
    if (__builtin_mul_overflow(si.floats_per_frame(), size_t{si.frame_count}, &floats) ||
        floats > std::numeric_limits<size_t>::max() / sizeof(float)) {
      return invalid(kFn, std::to_string(si.frame_count) + " frames x " + std::to_string(si.vertex_count) +
                              " vertices do not fit in memory");
    }
    // The library's own triangle type (a copy: a face list is small next to
    // the frames), each index checked.
    std::vector<meshseq::Triangle> triangles(face_count);
    if (face_count != 0) std::memcpy(triangles.data(), faces, triangles.size() * sizeof(meshseq::Triangle));
    for (size_t i = 0; i < 3 * size_t{face_count}; ++i) {
      if (faces[i] >= si.vertex_count) {
        return invalid(kFn, "face " + std::to_string(i / 3) + " references vertex " + std::to_string(faces[i]) +
                                " but there are " + std::to_string(si.vertex_count) + " vertices");
      }
    }

    std::vector<uint8_t> bytes;
    auto encoded = meshseq::encode(si, std::span<const float>(positions, floats), triangles, o, &bytes);
    if (!encoded.ok()) return meshseq::c_api::report(encoded.status());
    auto* data = static_cast<uint8_t*>(std::malloc(bytes.empty() ? 1 : bytes.size()));
    if (data == nullptr) return meshseq::c_api::set_error(MSQ_OUT_OF_MEMORY, kFn, "out of memory");
    std::memcpy(data, bytes.data(), bytes.size());
    *out_data = data;
    *out_size = bytes.size();
    if (result != nullptr) {
      msq_encode_result r{};
      r.bytes = encoded->bytes;
      r.bpvf = encoded->bpvf;
      r.kg_error_percent = encoded->error.kg_error_percent;
      r.rmse = encoded->error.rmse;
      r.max_abs_error = encoded->error.max_abs_error;
      r.psnr_db = encoded->error.psnr_db;
      r.seconds = encoded->seconds;
      r.attempts = encoded->attempts;
      *result = r;
    }
    return meshseq::c_api::ok();
  });
}

}  // extern "C"
