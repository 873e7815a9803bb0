// meshseq eval -i REFERENCE -t TEST [--mesh MESH.obj] [--json]
#include <cstdio>

#include "io_cli.h"
#include "meshseq/metrics/metrics.h"

namespace meshseq::cli {

namespace {

struct EvalArgs {
  std::string reference, test;
  InputOptions in;
  bool json = false;
};

int run_eval(const EvalArgs& a) {
  if (auto code = usage_if_no_format(a.reference)) return *code;
  if (auto code = usage_if_no_format(a.test)) return *code;
  StatusOr<std::unique_ptr<FrameSource>> ref = io::open_source(a.reference, a.in.for_input(a.reference, true));
  if (!ref.ok()) return report(ref.status());
  StatusOr<std::unique_ptr<FrameSource>> test = io::open_source(a.test, a.in.for_input(a.test, true));
  if (!test.ok()) return report(test.status());
  StatusOr<ErrorMetrics> m = compare_sequences(**ref, **test);
  if (!m.ok()) return report(m.status().context(fmt::format("{} vs {}", a.reference, a.test)));
  if (a.json) {
    nlohmann::json j;
    j["frames"] = m->frames;
    j["vertices"] = m->vertices;
    j["kg_error_percent"] = json_number(m->kg_error_percent);
    j["rmse"] = m->rmse;
    j["max_abs_error"] = m->max_abs_error;
    j["psnr_db"] = json_number(m->psnr_db);
    j["bbox_diagonal"] = m->bbox_diagonal;
    std::printf("%s\n", j.dump().c_str());
    return kExitOk;
  }
  fmt::print("frames         {}\n", m->frames);
  fmt::print("vertices       {}\n", m->vertices);
  fmt::print("KG error       {:.6g} %\n", m->kg_error_percent);
  fmt::print("RMSE           {:.6g}\n", m->rmse);
  fmt::print("max abs error  {:.6g}\n", m->max_abs_error);
  fmt::print("PSNR           {:.6g} dB (bounding-box diagonal {:.6g})\n", m->psnr_db, m->bbox_diagonal);
  return kExitOk;
}

}  // namespace

void add_eval(CLI::App& app, Action& action) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand("eval", "error of a test sequence against a reference");
  cmd->add_option("-i,--input", args->reference, "reference sequence")->required();
  cmd->add_option("-t,--test", args->test, "test sequence (e.g. a decoded one)")->required();
  cmd->add_flag("--json", args->json, "print one JSON object");
  args->in.add_to(cmd);
  cmd->callback([&action, args] { action = [args] { return run_eval(*args); }; });
}

}  // namespace meshseq::cli
