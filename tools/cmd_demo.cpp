// meshseq demo: the main job on the embedded sample animation. Generates the
// sample (a bending, twisting tube), writes it as glTF, encodes it, decodes
// the .msq back to glTF and evaluates the result, printing a summary.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cli.h"
#include "meshseq/io/formats.h"
#include "meshseq/meshseq.h"
#include "meshseq/metrics/metrics.h"
#include "meshseq/sample/sample.h"
#include "report.h"

namespace meshseq::cli {
namespace {

struct DemoArgs {
  std::string dir = "meshseq-demo";
  EncodeOptions options;
};

int run_demo(const DemoArgs& a) {
  std::error_code ec;
  std::filesystem::create_directories(a.dir, ec);
  if (ec) return report(IoError("{}: cannot create folder: {}", a.dir, ec.message()));
  const std::string original = a.dir + "/sample.glb";
  const std::string compressed = a.dir + "/sample.msq";
  const std::string decoded = a.dir + "/decoded.glb";

  Sequence s = make_sample_animation();
  std::printf("sample: %u frames x %u vertices, %zu faces (a bending, twisting tube)\n", s.info.frame_count,
              s.info.vertex_count, s.connectivity.triangles.size());
  auto src = make_memory_source(s);
  {
    io::SinkOptions so;
    so.overwrite = true;
    auto sink = io::open_sink(original, s.info, &s.connectivity, so);
    if (!sink.ok()) return report(sink.status());
    if (Status st = copy_frames(*src, **sink); !st.ok()) return report(st);
  }
  auto enc = encode_file(*src, a.options, compressed, true);
  if (!enc.ok()) return report(enc.status());
  print_encode_summary(compressed, *enc);

  const auto start = std::chrono::steady_clock::now();
  auto decoder = Decoder::open_file(compressed);
  if (!decoder.ok()) return report(decoder.status());
  {
    io::SinkOptions so;
    so.overwrite = true;
    auto sink = io::open_sink(decoded, decoder->info(), decoder->connectivity(), so);
    if (!sink.ok()) return report(sink.status());
    if (Status st = copy_frames(*decoder, **sink); !st.ok()) return report(st);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s: decoded in %.3f s\n", decoded.c_str(), seconds);

  auto ref = io::open_source(original);
  auto test = io::open_source(decoded);
  if (!ref.ok()) return report(ref.status());
  if (!test.ok()) return report(test.status());
  auto m = compare_sequences(**ref, **test);
  if (!m.ok()) return report(m.status());
  std::printf("eval %s vs %s: KG error %.4f %%, RMSE %.3g, max error %.3g, PSNR %.1f dB\n", original.c_str(),
              decoded.c_str(), m->kg_error_percent, m->rmse, m->max_abs_error, m->psnr_db);
  return kExitOk;
}

}  // namespace

void add_demo(CLI::App& app, Action& action) {
  auto a = std::make_shared<DemoArgs>();
  auto* cmd = app.add_subcommand("demo", "Encode, decode and evaluate the embedded sample animation");
  cmd->add_option("-o,--output", a->dir, "Folder for the sample, the .msq and the decoded animation")
      ->capture_default_str();
  cmd->add_option("--quality", a->options.quality, "Quantizer step exponent")->capture_default_str();
  cmd->callback([a, &action] { action = [a] { return run_demo(*a); }; });
}

}  // namespace meshseq::cli
