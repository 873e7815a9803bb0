// rd_baselines: the baseline coders of the rate-distortion benchmark
// (scripts/rd_benchmark.sh, bench/rd/README.md).
//
//   rd_baselines tg    encode -i IN [--mesh M] -o OUT --bits Q [--connectivity auto|tg|index-delta] [--keep-order] [-r
//   R.json] rd_baselines tg    decode -i OUT -o DEC.pc2 rd_baselines pca   encode -i IN [--mesh M] -o OUT --components
//   K --bits Q [-r R.json] rd_baselines pca   decode -i OUT -o DEC.pc2 rd_baselines draco encode -i IN [--mesh M] -o
//   OUT --qp Q [--level 7] [-r R.json] rd_baselines draco ids    -i IN [--mesh M] -o OUT.ids --qp Q [--level 7]
//   rd_baselines draco decode -i OUT --ids OUT.ids -o DEC.pc2
//   rd_baselines raw   -i IN [--mesh M] -o OUT.f32      (the float32 frames, for xz and zstd)
//   rd_baselines sample -o OUT [--around A --along B --frames F]   (a small generated animation)
//
// The encoded file is the counted output. Per-frame coders that renumber
// vertices also write OUT.ids (tg: when renumbered), the uncounted
// correspondence to the input order, which their decoder reads from beside
// the input (or --ids).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <memory>

#include "draco_coder.h"
#include "meshseq/core/file.h"
#include "meshseq/io/formats.h"
#include "meshseq/sample/sample.h"
#include "pca_coder.h"
#include "rd_common.h"
#include "tg_static.h"

namespace meshseq::rd {
namespace {

int fail(const Status& s) {
  std::fprintf(stderr, "rd_baselines: %s\n", s.message().c_str());
  return s.code() == StatusCode::kInvalidArgument ? 2 : 1;
}

struct Args {
  std::string input, mesh, output, report, ids, connectivity = "auto";
  int bits = 12, components = 16, qp = 11, level = 7;
  bool keep_order = false;
  SampleOptions sample{16, 16, 20, 25.0};
};

Status finish_encode(const Args& a, std::vector<uint8_t> file, EncodeReport report) {
  MESHSEQ_RETURN_IF_ERROR(write_file_atomic(a.output, file, true));
  if (!a.report.empty()) MESHSEQ_RETURN_IF_ERROR(write_report(a.report, report));
  std::printf("%s: %llu bytes (%s %s)\n", a.output.c_str(), static_cast<unsigned long long>(report.bytes),
              report.coder.c_str(), report.params.c_str());
  return Status();
}

Status run_tg_encode(const Args& a) {
  MESHSEQ_ASSIGN_OR_RETURN(Sequence s, load_sequence(a.input, a.mesh));
  TgOptions o;
  o.bits = a.bits;
  o.connectivity = a.connectivity;
  o.keep_vertex_order = a.keep_order;
  std::vector<uint8_t> file;
  Correspondence order;
  MESHSEQ_ASSIGN_OR_RETURN(EncodeReport report, tg_encode(s, o, &file, &order));
  if (!order.frames.empty()) MESHSEQ_RETURN_IF_ERROR(write_correspondence(a.output + ".ids", order));
  return finish_encode(a, std::move(file), report);
}

Status run_tg_decode(const Args& a) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> file, read_file(a.input));
  const std::string ids_path = a.ids.empty() ? a.input + ".ids" : a.ids;
  Correspondence order;
  const bool have_ids = path_exists(ids_path);
  if (have_ids) {
    MESHSEQ_ASSIGN_OR_RETURN(order, read_correspondence(ids_path));
  }
  MESHSEQ_ASSIGN_OR_RETURN(Sequence s, tg_decode(file, have_ids ? &order : nullptr, a.input));
  return write_sequence(a.output, s);
}

Status run_pca_encode(const Args& a) {
  MESHSEQ_ASSIGN_OR_RETURN(Sequence s, load_sequence(a.input, a.mesh));
  PcaOptions o;
  o.components = a.components;
  o.bits = a.bits;
  o.connectivity = a.connectivity;
  std::vector<uint8_t> file;
  MESHSEQ_ASSIGN_OR_RETURN(EncodeReport report, pca_encode(s, o, &file));
  return finish_encode(a, std::move(file), report);
}

Status run_pca_decode(const Args& a) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> file, read_file(a.input));
  MESHSEQ_ASSIGN_OR_RETURN(Sequence s, pca_decode(file, a.input));
  return write_sequence(a.output, s);
}

DracoOptions draco_options(const Args& a) {
  DracoOptions o;
  o.qp = a.qp;
  o.level = a.level;
  return o;
}

Status run_draco_encode(const Args& a) {
  MESHSEQ_ASSIGN_OR_RETURN(Sequence s, load_sequence(a.input, a.mesh));
  std::vector<uint8_t> file;
  MESHSEQ_ASSIGN_OR_RETURN(EncodeReport report, draco_encode(s, draco_options(a), &file));
  return finish_encode(a, std::move(file), report);
}

Status run_draco_ids(const Args& a) {
  MESHSEQ_ASSIGN_OR_RETURN(Sequence s, load_sequence(a.input, a.mesh));
  MESHSEQ_ASSIGN_OR_RETURN(Correspondence ids, draco_correspondence(s, draco_options(a)));
  return write_correspondence(a.output, ids);
}

Status run_draco_decode(const Args& a) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> file, read_file(a.input));
  MESHSEQ_ASSIGN_OR_RETURN(Correspondence ids, read_correspondence(a.ids.empty() ? a.input + ".ids" : a.ids));
  MESHSEQ_ASSIGN_OR_RETURN(Sequence s, draco_decode(file, ids, a.input));
  return write_sequence(a.output, s);
}

Status run_raw(const Args& a) {
  io::SourceOptions options;
  options.mesh_path = a.mesh;
  MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<FrameSource> source, io::open_source(a.input, options));
  MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput out, AtomicOutput::create(a.output, true));
  std::vector<float> frame(source->info().floats_per_frame());
  for (uint32_t f = 0; f < source->info().frame_count; ++f) {
    MESHSEQ_RETURN_IF_ERROR(source->read_frame(f, frame));
    // Little endian float32, as PC2 stores them.
    MESHSEQ_RETURN_IF_ERROR(out.write(frame.data(), frame.size() * sizeof(float)));
  }
  return out.commit();
}

Status run_sample(const Args& a) { return write_sequence(a.output, make_sample_animation(a.sample)); }

void add_io(CLI::App* cmd, Args& a, bool encode) {
  cmd->add_option("-i,--input", a.input, encode ? "Input animation (any format meshseq reads)" : "Encoded file")
      ->required();
  cmd->add_option("-o,--output", a.output, "Output file")->required();
  if (encode) {
    cmd->add_option("--mesh", a.mesh, "OBJ with the faces of a point cache");
    cmd->add_option("-r,--report", a.report, "Write a JSON report (bytes, connectivity bytes, seconds)");
  } else {
    cmd->add_option("--ids", a.ids, "Correspondence file (default: INPUT.ids)");
  }
}

}  // namespace
}  // namespace meshseq::rd

int main(int argc, char** argv) {
  using namespace meshseq::rd;
  CLI::App app{"Baseline coders of the meshseq rate-distortion benchmark"};
  app.require_subcommand(1);
  Args a;
  std::function<meshseq::Status()> action;
  auto coder = [&](const char* name, const char* help) {
    auto* c = app.add_subcommand(name, help);
    c->require_subcommand(1);
    return c;
  };
  auto* tg = coder("tg", "Static per-frame coder: connectivity + parallelogram prediction (the paper's TG)");
  auto* tg_enc = tg->add_subcommand("encode", "Encode");
  add_io(tg_enc, a, true);
  tg_enc->add_option("--bits", a.bits, "Quantization bits (8-16)")->capture_default_str();
  tg_enc->add_option("--connectivity", a.connectivity, "tg, index-delta or auto")->capture_default_str();
  tg_enc->add_flag("--keep-order", a.keep_order, "Code the permutation to the input order in every frame");
  tg_enc->callback([&] { action = [&] { return run_tg_encode(a); }; });
  auto* tg_dec = tg->add_subcommand("decode", "Decode to any format (e.g. .pc2)");
  add_io(tg_dec, a, false);
  tg_dec->callback([&] { action = [&] { return run_tg_decode(a); }; });

  auto* pca = coder("pca", "Principal components of the trajectory matrix (Alexa and Mueller)");
  auto* pca_enc = pca->add_subcommand("encode", "Encode");
  add_io(pca_enc, a, true);
  pca_enc->add_option("--components", a.components, "Components k")->capture_default_str();
  pca_enc->add_option("--bits", a.bits, "Quantizer step = bbox diagonal x 2^-bits")->capture_default_str();
  pca_enc->add_option("--connectivity", a.connectivity, "tg, index-delta or auto")->capture_default_str();
  pca_enc->callback([&] { action = [&] { return run_pca_encode(a); }; });
  auto* pca_dec = pca->add_subcommand("decode", "Decode to any format (e.g. .pc2)");
  add_io(pca_dec, a, false);
  pca_dec->callback([&] { action = [&] { return run_pca_decode(a); }; });

  auto* draco = coder("draco", "Draco per frame");
  auto* dr_enc = draco->add_subcommand("encode", "Encode (the counted pass)");
  add_io(dr_enc, a, true);
  auto* dr_ids = draco->add_subcommand("ids", "Second, uncounted pass: the correspondence to the input order");
  add_io(dr_ids, a, true);
  for (auto* c : {dr_enc, dr_ids}) {
    c->add_option("--qp", a.qp, "Position quantization bits")->capture_default_str();
    c->add_option("--level", a.level, "Compression level 0-10")->capture_default_str();
  }
  dr_enc->callback([&] { action = [&] { return run_draco_encode(a); }; });
  dr_ids->callback([&] { action = [&] { return run_draco_ids(a); }; });
  auto* dr_dec = draco->add_subcommand("decode", "Decode to any format (e.g. .pc2)");
  add_io(dr_dec, a, false);
  dr_dec->callback([&] { action = [&] { return run_draco_decode(a); }; });

  auto* raw = app.add_subcommand("raw", "Write the float32 frames (little endian, as PC2) for xz and zstd");
  raw->add_option("-i,--input", a.input, "Input animation")->required();
  raw->add_option("--mesh", a.mesh, "OBJ with the faces of a point cache");
  raw->add_option("-o,--output", a.output, "Output file")->required();
  raw->callback([&] { action = [&] { return run_raw(a); }; });

  auto* sample = app.add_subcommand("sample", "Write the generated tube animation (small, for tests)");
  sample->add_option("-o,--output", a.output, "Output (.glb, .pc2 + no faces, OBJ pattern, ...)")->required();
  sample->add_option("--around", a.sample.around, "Vertices around the tube")->capture_default_str();
  sample->add_option("--along", a.sample.along, "Rings along the tube")->capture_default_str();
  sample->add_option("--frames", a.sample.frames, "Frames")->capture_default_str();
  sample->callback([&] { action = [&] { return run_sample(a); }; });

  CLI11_PARSE(app, argc, argv);
  const meshseq::Status s = action();
  return s.ok() ? 0 : fail(s);
}
