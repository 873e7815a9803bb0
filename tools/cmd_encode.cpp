// meshseq encode: compress an animation into a .msq file.
#include <unistd.h>

#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "encode_gltf.h"
#include "meshseq/core/file.h"
#include "meshseq/io/formats.h"
#include "meshseq/meshseq.h"
#include "report.h"

namespace meshseq::cli {
namespace {

struct EncodeArgs {
  std::string input, mesh, output, report_path, rate_plan;
  EncodeOptions options;
  bool overwrite = false, verbose = false, no_compensation = false, drop_vertex_order = false;
  // glTF output (encode_gltf.h); given_for_gltf: --gltf-compression or --normals was given.
  std::string gltf_compression = "meshopt";
  bool normals = false, given_for_gltf = false;
  uint32_t gltf_range_frames = 512, gltf_targets = 256;
};

int run_encode(const EncodeArgs& a) {
  keep_freed_memory();
  const StatusOr<io::Format> format = io::format_from_path(a.output);
  if (format.ok() && (*format == io::Format::kGlb || *format == io::Format::kGltf)) {
    return run_encode_gltf({a.input, a.mesh, a.output, a.report_path, a.options.target_bpvf, a.options.target_kg,
                            a.options.quality, a.gltf_compression, a.normals, a.gltf_range_frames, a.gltf_targets,
                            a.overwrite});
  }
  if (a.given_for_gltf) return usage_error("--gltf-* options and --normals are for .glb and .gltf outputs");
  if (format.ok() && *format != io::Format::kMsq) {
    return usage_error("encode writes .msq, .glb or .gltf files; use `meshseq convert` for " + a.output);
  }
  if (Status s = check_output_path(a.output, a.overwrite); !s.ok()) return report(s);
  if (!a.report_path.empty()) {
    if (Status s = check_output_path(a.report_path, a.overwrite); !s.ok()) return report(s);
  }
  EncodeOptions options = a.options;
  options.compensation = !a.no_compensation;
  options.keep_vertex_order = !a.drop_vertex_order;
  if (!a.rate_plan.empty()) options.rate_plan = a.rate_plan == "sequence" ? RatePlan::kSequence : RatePlan::kGof;
  if (Status s = validate(options); !s.ok()) return usage_error(s.message());
  io::SourceOptions so;
  so.mesh_path = a.mesh;
  auto source = io::open_source(a.input, so);
  if (!source.ok()) return report(source.status());
  if (a.verbose) {
    // On a terminal one line redrawn in place; into a log or a pipe one line
    // per update (carriage returns would pile up on a single line there).
    const bool terminal = isatty(STDERR_FILENO) == 1;
    options.progress = [terminal](uint32_t done, uint32_t total) {
      std::fprintf(stderr, "%smeshseq: encoded %u of %u frames (%.0f %%)%s", terminal ? "\r" : "", done, total,
                   100.0 * done / total, terminal && done < total ? "" : "\n");
    };
  }
  auto result = encode_file(**source, options, a.output, a.overwrite);
  if (!result.ok()) return report(result.status());
  print_encode_summary(a.output, *result);
  if (!a.report_path.empty()) {
    nlohmann::json j = encode_report_json(*result, options);
    j["input"] = a.input;
    j["output"] = a.output;
    if (Status s = write_json_file(a.report_path, j, a.overwrite); !s.ok()) return report(s);
  }
  return kExitOk;
}

}  // namespace

void add_encode(CLI::App& app, Action& action) {
  auto a = std::make_shared<EncodeArgs>();
  auto* cmd =
      app.add_subcommand("encode", "Compress an animation into a .msq file (or a .glb/.gltf morph-target basis)");
  cmd->add_option("-i,--input", a->input, "Input animation (.pc2, .mdd, .glb, .gltf, OBJ folder or pattern)")
      ->required();
  cmd->add_option("--mesh", a->mesh, "OBJ giving the connectivity of a point cache");
  cmd->add_option("-o,--output", a->output, "Output .msq file, or .glb / .gltf (a morph-target basis viewers play)")
      ->required();
  auto* bpvf = cmd->add_option("--bpvf", a->options.target_bpvf,
                               "Target rate in bits per vertex per frame (every byte of the file counted)");
  auto* kg = cmd->add_option("--kg", a->options.target_kg, "Target KG error in percent");
  bpvf->excludes(kg);
  cmd->add_option("--quality", a->options.quality,
                  "Uniform quantizer step = bounding-box diagonal x 2^-Q for every subband")
      ->capture_default_str();
  const std::map<std::string, TemporalTransform> transforms{{"klt", TemporalTransform::kKlt},
                                                            {"lifting", TemporalTransform::kLifting}};
  cmd->add_option("--transform", a->options.transform,
                  "Temporal transform: klt (a trajectory KLT per window, the default profile's default) or "
                  "lifting (the paper's (2,0) lifting over GOFs; --profile paper's only one)")
      ->transform(CLI::CheckedTransformer(transforms, CLI::ignore_case));
  cmd->add_option("--window", a->options.window,
                  "KLT: frames per window (1..256); 0 = windows of nearly equal length, at most 256 frames")
      ->capture_default_str();
  cmd->add_option("--gof", a->options.gof, "Lifting: frames per GOF, a multiple of 2^levels; 0 = the whole sequence")
      ->capture_default_str();
  cmd->add_option("--levels", a->options.levels, "Lifting: temporal lifting levels")->capture_default_str();
  cmd->add_option("--clusters", a->options.clusters,
                  "Displacement clusters per frame (1..64; default 4 with --profile paper, else 1)");
  cmd->add_flag("--no-compensation", a->no_compensation,
                "Code without geometry compensation (the paper's reference [8])");
  const std::map<std::string, Profile> profiles{{"default", Profile::kDefault}, {"paper", Profile::kPaper}};
  cmd->add_option("--profile", a->options.profile, "default (the best coder) or paper (exactly the paper's coder)")
      ->transform(CLI::CheckedTransformer(profiles, CLI::ignore_case));
  cmd->add_option("--rate-plan", a->rate_plan,
                  "How --bpvf / --kg spread over the GOFs: sequence (one multiplier planned over the whole "
                  "sequence; the default profile's default) or gof (a budget per GOF, the paper's; --profile "
                  "paper's default)")
      ->check(CLI::IsMember({"sequence", "gof"}));
  cmd->add_flag("--no-vertex-order", a->drop_vertex_order,
                "Do not send the permutation that restores the input vertex order (smaller; the decoded "
                "vertices then come in the connectivity coder's order, consistently in faces and frames)");
  cmd->add_option("-r,--report", a->report_path,
                  "Write a JSON report of the encode (with the model, step, predicted and actual bits per subband)");
  cmd->add_flag("--keep-model", a->options.keep_model,
                "Keep the allocation's model (per subband: GGD parameters, predicted bits) in the file for "
                "`meshseq info` (an 'M' chunk that decoders skip; about 130 bytes per GOF, counted in --bpvf)");
  auto* gltf_compression =
      cmd->add_option("--gltf-compression", a->gltf_compression,
                      "glTF output: meshopt (KHR_mesh_quantization + EXT_meshopt_compression, the default), "
                      "quantize (KHR_mesh_quantization only) or none (plain float, for importers without them)")
          ->check(CLI::IsMember({"meshopt", "quantize", "none"}));
  auto* normals = cmd->add_flag("--normals", a->normals, "glTF output: store normals (viewers compute them otherwise)");
  auto* range_frames = cmd->add_option("--gltf-range-frames", a->gltf_range_frames,
                                       "glTF output: frames per basis at most (longer sequences get several, one "
                                       "node each)")
                           ->capture_default_str();
  auto* targets = cmd->add_option("--gltf-targets", a->gltf_targets,
                                  "glTF output: morph targets per basis at most (1..256; a basis that needs more is "
                                  "split in two)")
                      ->capture_default_str();
  cmd->add_flag("-y,--overwrite", a->overwrite, "Overwrite existing outputs");
  cmd->add_flag("-v,--verbose", a->verbose, "Show progress");
  cmd->callback([a, &action, gltf_compression, normals, range_frames, targets] {
    a->given_for_gltf = gltf_compression->count() + normals->count() + range_frames->count() + targets->count() > 0;
    action = [a] { return run_encode(*a); };
  });
}

}  // namespace meshseq::cli
