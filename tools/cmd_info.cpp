// meshseq info -i FILE [--mesh MESH.obj] [--json]
#include <cstdio>
#include <limits>

#include "io_cli.h"
#include "meshseq/meshseq.h"
#include "report.h"

namespace meshseq::cli {

namespace {

struct InfoArgs {
  std::string input;
  InputOptions in;
  bool json = false;
};

// .msq files: what the container holds (parameters, bits per part, steps).
int info_msq(const InfoArgs& a) {
  auto decoder = Decoder::open_file(a.input);
  if (!decoder.ok()) return report(decoder.status());
  auto r = decoder->report();
  if (!r.ok()) return report(r.status());
  const Header& h = decoder->header();
  const SubbandTable table = subband_table(*r, h.levels, true);
  if (a.json) {
    nlohmann::json j = msq_report_json(h, decoder->bytes(), *r);
    j["file"] = a.input;
    add_subbands_json(table, j);
    std::printf("%s\n", j.dump().c_str());
  } else {
    print_msq_report(a.input, h, decoder->bytes(), *r);
    print_subband_table(table);
  }
  return kExitOk;
}

int run_info(const InfoArgs& a) {
  if (auto code = usage_if_no_format(a.input)) return *code;
  if (*io::format_from_path(a.input) == io::Format::kMsq) return info_msq(a);
  StatusOr<io::OpenedSource> opened = io::open_source_described(a.input, a.in.for_input(a.input));
  if (!opened.ok()) return report(opened.status());
  FrameSource& src = *opened->source;
  const SequenceInfo& info = src.info();
  // Bounding box of every frame, streamed (this also checks every frame).
  double lo[3], hi[3];
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::numeric_limits<double>::infinity();
    hi[c] = -std::numeric_limits<double>::infinity();
  }
  std::vector<float> frame(info.floats_per_frame());
  for (uint32_t k = 0; k < info.frame_count; ++k) {
    if (Status s = src.read_frame(k, frame); !s.ok()) return report(s);
    for (size_t i = 0; i < frame.size(); ++i) {
      lo[i % 3] = std::min<double>(lo[i % 3], frame[i]);
      hi[i % 3] = std::max<double>(hi[i % 3], frame[i]);
    }
  }
  const uint64_t raw = uint64_t{12} * info.vertex_count * info.frame_count;
  const Connectivity* c = src.connectivity();
  if (a.json) {
    nlohmann::json j;
    j["file"] = a.input;
    j["format"] = io::format_name(opened->format);
    j["frames"] = info.frame_count;
    j["vertices"] = info.vertex_count;
    j["faces"] = c ? nlohmann::json(c->triangles.size()) : nlohmann::json(nullptr);
    j["frame_rate"] = info.frame_rate > 0 ? nlohmann::json(info.frame_rate) : nlohmann::json(nullptr);
    j["start_time"] = info.start_time;
    j["bbox_min"] = {lo[0], lo[1], lo[2]};
    j["bbox_max"] = {hi[0], hi[1], hi[2]};
    j["raw_bytes"] = raw;
    j["bytes"] = opened->input_bytes;
    std::printf("%s\n", j.dump().c_str());
    return kExitOk;
  }
  std::string faces =
      c ? fmt::format("{}", c->triangles.size()) : std::string("unknown (a point cache: give its faces with --mesh)");
  std::string rate = info.frame_rate > 0 ? fmt::format("{:g} fps", info.frame_rate) : std::string("not stored");
  fmt::print("file        {}\n", a.input);
  fmt::print("format      {}\n", io::format_name(opened->format));
  fmt::print("frames      {}\n", info.frame_count);
  fmt::print("vertices    {}\n", info.vertex_count);
  fmt::print("faces       {}\n", faces);
  fmt::print("frame rate  {}\n", rate);
  fmt::print("bbox min    {:.7g} {:.7g} {:.7g}\n", lo[0], lo[1], lo[2]);
  fmt::print("bbox max    {:.7g} {:.7g} {:.7g}\n", hi[0], hi[1], hi[2]);
  fmt::print("raw size    {} bytes (float32, 12 x vertices x frames)\n", raw);
  fmt::print("file size   {} bytes\n", opened->input_bytes);
  return kExitOk;
}

}  // namespace

void add_info(CLI::App& app, Action& action) {
  auto args = std::make_shared<InfoArgs>();
  auto* cmd = app.add_subcommand("info", "frames, vertices, faces, bounding box and sizes of a file");
  cmd->add_option("-i,--input", args->input, "file, folder or pattern")->required();
  cmd->add_flag("--json", args->json, "print one JSON object");
  args->in.add_to(cmd);
  cmd->callback([&action, args] { action = [args] { return run_info(*args); }; });
}

}  // namespace meshseq::cli
