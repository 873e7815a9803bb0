// meshseq decode: decompress a .msq file into any output format.
#include <chrono>
#include <cstdio>

#include "cli.h"
#include "meshseq/core/file.h"
#include "meshseq/io/formats.h"
#include "meshseq/meshseq.h"

namespace meshseq::cli {
namespace {

struct DecodeArgs {
  std::string input, output;
  bool overwrite = false;
};

int run_decode(const DecodeArgs& a) {
  if (Status s = check_output_path(a.output, a.overwrite); !s.ok()) return report(s);
  const auto start = std::chrono::steady_clock::now();
  auto decoder = Decoder::open_file(a.input);
  if (!decoder.ok()) return report(decoder.status());
  Decoder& d = *decoder;
  io::SinkOptions so;
  so.overwrite = a.overwrite;
  auto sink = io::open_sink(a.output, d.info(), d.connectivity(), so);
  if (!sink.ok()) return report(sink.status());
  if (Status s = copy_frames(d, **sink); !s.ok()) return report(s);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double vf = static_cast<double>(d.info().vertex_count) * d.info().frame_count;
  std::printf("%s: %u frames x %u vertices, %.2f s (%.1f M vertex-frames/s)\n", a.output.c_str(), d.info().frame_count,
              d.info().vertex_count, seconds, vf / seconds / 1e6);
  return kExitOk;
}

}  // namespace

void add_decode(CLI::App& app, Action& action) {
  auto a = std::make_shared<DecodeArgs>();
  auto* cmd = app.add_subcommand("decode", "Decompress a .msq file");
  cmd->add_option("-i,--input", a->input, "Input .msq file")->required();
  cmd->add_option("-o,--output", a->output, "Output (.pc2, .mdd, .glb, .gltf, OBJ folder or pattern)")->required();
  cmd->add_flag("-y,--overwrite", a->overwrite, "Overwrite an existing output");
  cmd->callback([a, &action] { action = [a] { return run_decode(*a); }; });
}

}  // namespace meshseq::cli
