// meshseq encode -o OUT.glb|OUT.gltf: a morph-target basis every viewer plays.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "encode_gltf.h"
#include "meshseq/basis/gltf_basis.h"
#include "meshseq/core/file.h"
#include "meshseq/io/formats.h"
#include "report.h"

namespace meshseq::cli {

namespace {

nlohmann::json gltf_report_json(const basis::GltfBasisResult& r, const basis::GltfBasisOptions& o) {
  nlohmann::json j;
  j["format"] = "gltf-basis";
  j["frames"] = r.frames;
  j["vertices"] = r.vertices;
  j["bytes"] = r.bytes;
  j["bpvf"] = r.bpvf();
  j["kg_error_percent"] = r.error.kg_error_percent;
  j["max_abs_error"] = r.error.max_abs_error;
  j["rmse"] = r.error.rmse;
  j["psnr_db"] = std::isfinite(r.error.psnr_db) ? nlohmann::json(r.error.psnr_db) : nlohmann::json(nullptr);
  j["encode_seconds"] = r.seconds;
  j["gltf_compression"] = io::gltf_compression_name(o.compression);
  j["normals"] = o.normals;
  j["rate_control"] = o.target_bpvf ? "bpvf" : o.target_kg ? "kg" : "quality";
  if (o.target_bpvf) j["target_bpvf"] = *o.target_bpvf;
  if (o.target_kg) j["target_kg_percent"] = *o.target_kg;
  j["quality"] = o.quality;
  j["step"] = r.step;
  j["attempts"] = r.attempts;
  nlohmann::json ranges = nlohmann::json::array();
  for (const basis::RangeReport& g : r.ranges) {
    ranges.push_back({{"first_frame", g.first_frame},
                      {"frames", g.frames},
                      {"targets", g.targets},
                      {"targets_int8", g.targets8},
                      {"keys", g.keys}});
  }
  j["ranges"] = std::move(ranges);
  return j;
}

}  // namespace

int run_encode_gltf(const EncodeGltfRequest& r) {
  basis::GltfBasisOptions o;
  o.target_bpvf = r.target_bpvf;
  o.target_kg = r.target_kg;
  o.quality = r.quality;
  o.normals = r.normals;
  o.max_range_frames = r.range_frames;
  o.max_targets = r.max_targets;
  o.compression = r.compression == "none"       ? io::GltfCompression::kNone
                  : r.compression == "quantize" ? io::GltfCompression::kQuantize
                                                : io::GltfCompression::kMeshopt;
  if (Status s = basis::validate_options(o); !s.ok()) return usage_error(s.message());
  if (Status s = check_output_path(r.output, r.overwrite); !s.ok()) return report(s);
  if (!r.report_path.empty()) {
    if (Status s = check_output_path(r.report_path, r.overwrite); !s.ok()) return report(s);
  }
  io::SourceOptions so;
  so.mesh_path = r.mesh;
  auto source = io::open_source(r.input, so);
  if (!source.ok()) return report(source.status());
  auto result = basis::encode_gltf_basis_file(**source, r.output, r.overwrite, o);
  if (!result.ok()) return report(result.status());
  uint32_t targets = 0;
  for (const basis::RangeReport& g : result->ranges) targets += g.targets;
  const double raw = 12.0 * result->vertices * result->frames;
  std::printf(
      "%s: %llu bytes, %.3f bpvf, %.1fx smaller than float32, %.2f s, KG error %.4f %% (%u morph targets in "
      "%zu range%s, %s)\n",
      r.output.c_str(), static_cast<unsigned long long>(result->bytes), result->bpvf(),
      raw / static_cast<double>(result->bytes), result->seconds, result->error.kg_error_percent, targets,
      result->ranges.size(), result->ranges.size() == 1 ? "" : "s", r.compression.c_str());
  if (!r.report_path.empty()) {
    nlohmann::json j = gltf_report_json(*result, o);
    j["input"] = r.input;
    j["output"] = r.output;
    if (Status s = write_json_file(r.report_path, j, r.overwrite); !s.ok()) return report(s);
  }
  return kExitOk;
}

}  // namespace meshseq::cli
