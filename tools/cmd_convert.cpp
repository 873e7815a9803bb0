// meshseq convert -i INPUT [--mesh MESH.obj] -o OUTPUT [-y]
#include <cstdio>

#include "io_cli.h"

namespace meshseq::cli {

namespace {

struct ConvertArgs {
  std::string input, output;
  InputOptions in;
  bool overwrite = false;
};

int run_convert(const ConvertArgs& a) {
  if (auto code = usage_if_no_format(a.input)) return *code;
  if (auto code = usage_if_no_format(a.output)) return *code;
  io::SinkOptions sink_options;
  sink_options.overwrite = a.overwrite;
  // Refuse an existing output before reading anything.
  if (Status s = io::check_sink_path(a.output, sink_options); !s.ok()) return report(s);
  StatusOr<std::unique_ptr<FrameSource>> source = io::open_source(a.input, a.in.for_input(a.input));
  if (!source.ok()) return report(source.status());
  FrameSource& src = **source;
  StatusOr<std::unique_ptr<FrameSink>> sink = io::open_sink(a.output, src.info(), src.connectivity(), sink_options);
  if (!sink.ok()) return report(sink.status());
  if (Status s = copy_frames(src, **sink); !s.ok()) return report(s);
  std::printf("meshseq: wrote %s: %u frames of %u vertices\n", a.output.c_str(), src.info().frame_count,
              src.info().vertex_count);
  return kExitOk;
}

}  // namespace

void add_convert(CLI::App& app, Action& action) {
  auto args = std::make_shared<ConvertArgs>();
  auto* cmd =
      app.add_subcommand("convert", "convert between PC2, MDD, OBJ sequences and glTF, keeping every float bit");
  cmd->add_option("-i,--input", args->input, "input file, folder or pattern")->required();
  cmd->add_option("-o,--output", args->output,
                  "output: .pc2, .mdd, .obj (one frame), .gltf, .glb, a folder (new ones end "
                  "in /) or a pattern such as out/f_%04d.obj")
      ->required();
  cmd->add_flag("-y,--overwrite", args->overwrite, "replace an existing output");
  args->in.add_to(cmd);
  cmd->callback([&action, args] { action = [args] { return run_convert(*args); }; });
}

}  // namespace meshseq::cli
