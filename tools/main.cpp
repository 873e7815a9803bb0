// meshseq: compress animated triangle meshes with fixed connectivity.
#include <cstdio>
#include <exception>

#include "cli.h"
#include "meshseq/version.h"

int main(int argc, char** argv) {
  using namespace meshseq::cli;
  CLI::App app{"meshseq: compression of animated triangle meshes with fixed connectivity"};
  app.set_version_flag("--version", std::string(meshseq::kVersionString));
  app.require_subcommand(1);
  Action action;
  add_encode(app, action);
  add_decode(app, action);
  add_info(app, action);
  add_eval(app, action);
  add_convert(app, action);
  add_demo(app, action);
  add_view(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  } catch (const CLI::ParseError& e) {
    // One line, like every other failure ("meshseq: ... (see meshseq --help)").
    return usage_error(e.what());
  }
  try {
    return action ? action() : kExitUsage;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "meshseq: out of memory\n");
    return kExitFailure;
  } catch (const std::exception& e) {
    // The library does not throw; this is a last line of defence.
    std::fprintf(stderr, "meshseq: internal error: %s\n", e.what());
    return kExitFailure;
  }
}
