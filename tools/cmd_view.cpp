// meshseq view -i X.msq [--ref ORIGINAL] [--port N] [--viewer DIR]
//
// Serves the web viewer (web/: the page, its JavaScript, the three.js loader
// in web/three, the WASM decoder in web/dist and three.js from
// web/node_modules) and the given files on 127.0.0.1, prints the URL that
// opens them, and runs until Ctrl-C.
//
// The viewer folder is the first of: --viewer DIR, $MESHSEQ_VIEWER_DIR,
// <folder of the executable>/../share/meshseq/viewer (an installed layout),
// and the source tree's web/ (compiled in as MESHSEQ_SOURCE_WEB_DIR). Only an
// explicit list of its files is served (static_server.h); the inputs are
// served as files/msq/NAME and files/ref/NAME.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cli.h"
#include "meshseq/io/formats.h"
#include "meshseq/meshseq.h"
#include "static_server.h"

#ifndef MESHSEQ_SOURCE_WEB_DIR
#define MESHSEQ_SOURCE_WEB_DIR ""
#endif

namespace meshseq::cli {

namespace {

namespace fs = std::filesystem;

struct ViewArgs {
  std::string input, reference, viewer;
  uint16_t port = 0;
};

// What a built viewer folder must hold (scripts/build_wasm.sh, npm ci in web/).
constexpr const char* kRequiredViewerFiles[] = {
    "index.html",         "viewer.js",          "msq.js",
    "three/MSQLoader.js", "three/MSQPlayer.js", "three/MSQWorker.js",
    "dist/msq_wasm.js",   "dist/msq_wasm.wasm", "node_modules/three/build/three.module.js",
};

std::vector<std::string> viewer_candidates(const std::string& explicit_dir) {
  if (!explicit_dir.empty()) return {explicit_dir};
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("MESHSEQ_VIEWER_DIR"); env != nullptr && *env != '\0') return {env};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back((exe.parent_path() / ".." / "share" / "meshseq" / "viewer").lexically_normal().string());
  if (std::string(MESHSEQ_SOURCE_WEB_DIR).size() > 0) dirs.push_back(MESHSEQ_SOURCE_WEB_DIR);
  return dirs;
}

// The first candidate holding a built viewer, or an error naming what is missing.
StatusOr<fs::path> find_viewer(const std::string& explicit_dir) {
  std::string missing;
  for (const std::string& dir : viewer_candidates(explicit_dir)) {
    std::string first_missing;
    for (const char* f : kRequiredViewerFiles) {
      if (!fs::is_regular_file(fs::path(dir) / f)) {
        first_missing = f;
        break;
      }
    }
    if (first_missing.empty()) return fs::path(dir);
    if (missing.empty()) missing = (fs::path(dir) / first_missing).string();
  }
  if (missing.empty()) return IoError("no viewer folder known (pass --viewer DIR)");
  return IoError(
      "the web viewer is not built ({} is missing): run scripts/build_wasm.sh and `npm ci` in web/ "
      "(scripts/setup.sh does both), or pass --viewer DIR",
      missing);
}

void add_file(ServedFiles& files, const std::string& url, const fs::path& path) {
  files[url] = {path.string(), content_type_for(path.filename().string())};
}

// Regular files (not symlinks) directly in `dir` whose extension is in `exts`.
void add_folder(ServedFiles& files, const fs::path& root, const std::string& sub,
                std::initializer_list<std::string_view> exts, bool recursive) {
  std::error_code ec;
  const fs::path dir = root / sub;
  auto take = [&](const fs::directory_entry& e) {
    if (!e.is_regular_file() || e.is_symlink()) return;
    const std::string ext = e.path().extension().string();
    if (std::find(exts.begin(), exts.end(), ext) == exts.end()) return;
    add_file(files, "/" + e.path().lexically_relative(root).generic_string(), e.path());
  };
  if (recursive) {
    for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) take(*it);
  } else {
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) take(*it);
  }
}

// The viewer's own files: its top-level page and scripts, the three.js
// loader, the WASM decoder, and three.js (the library and its example add-ons).
ServedFiles viewer_files(const fs::path& root) {
  ServedFiles files;
  add_folder(files, root, "", {".html", ".js", ".css", ".svg", ".png"}, false);
  add_folder(files, root, "three", {".js"}, false);
  add_folder(files, root, "dist", {".js", ".wasm"}, false);
  add_folder(files, root, "dist/mt", {".mjs", ".js", ".wasm"}, false);
  add_folder(files, root, "node_modules/three/build", {".js"}, false);
  add_folder(files, root, "node_modules/three/examples/jsm", {".js"}, true);
  return files;
}

// Formats the viewer reads as an original (web/reference.js).
bool viewer_reads_reference(const std::string& path) {
  StatusOr<io::Format> f = io::format_from_path(path);
  return f.ok() &&
         (*f == io::Format::kPc2 || *f == io::Format::kMdd || *f == io::Format::kGlb || *f == io::Format::kGltf);
}

const StaticServer* g_server = nullptr;

extern "C" void on_stop_signal(int) {
  if (g_server != nullptr) g_server->stop();
}

int run_view(const ViewArgs& a) {
  StatusOr<io::Format> format = io::format_from_path(a.input);
  if (!format.ok() || *format != io::Format::kMsq) return usage_error(a.input + ": view takes a .msq file");
  if (!a.reference.empty() && !viewer_reads_reference(a.reference)) {
    return usage_error(a.reference +
                       ": the viewer reads .pc2, .mdd, .glb and .gltf originals (OBJ sequences: "
                       "pick the files in the page)");
  }
  // Open both now, so a damaged or mismatched file fails here with one line
  // rather than in the browser.
  auto decoder = Decoder::open_file(a.input);
  if (!decoder.ok()) return report(decoder.status());
  if (!a.reference.empty()) {
    auto ref = io::open_source(a.reference);
    if (!ref.ok()) return report(ref.status());
    const SequenceInfo& r = (*ref)->info();
    const SequenceInfo& d = decoder->info();
    if (r.frame_count != d.frame_count || r.vertex_count != d.vertex_count) {
      return report(InvalidArgument("{} has {} frames of {} vertices but {} has {} of {}", a.reference, r.frame_count,
                                    r.vertex_count, a.input, d.frame_count, d.vertex_count));
    }
  }
  StatusOr<fs::path> viewer = find_viewer(a.viewer);
  if (!viewer.ok()) return report(viewer.status());

  ServedFiles files = viewer_files(*viewer);
  const std::string msq_name = fs::path(a.input).filename().string();
  const std::string msq_url = "files/msq/" + url_encode(msq_name);
  add_file(files, "/files/msq/" + msq_name, a.input);
  std::string query = "?msq=" + msq_url;
  if (!a.reference.empty()) {
    const std::string ref_name = fs::path(a.reference).filename().string();
    add_file(files, "/files/ref/" + ref_name, a.reference);
    query += "&ref=files/ref/" + url_encode(ref_name);
  }
  auto server = StaticServer::start(std::move(files), a.port);
  if (!server.ok()) return report(server.status());
  g_server = server->get();
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::printf("meshseq: viewer at http://127.0.0.1:%u/index.html%s\n", (*server)->port(), query.c_str());
  std::printf("meshseq: serving %s from %s; Ctrl-C stops\n", msq_name.c_str(), viewer->string().c_str());
  std::fflush(stdout);
  (*server)->run();
  g_server = nullptr;
  return kExitOk;
}

}  // namespace

void add_view(CLI::App& app, Action& action) {
  auto args = std::make_shared<ViewArgs>();
  auto* cmd = app.add_subcommand("view", "show a .msq in the web viewer (serves it on 127.0.0.1, prints the URL)");
  cmd->add_option("-i,--input", args->input, "compressed file (.msq)")->required();
  cmd->add_option("--ref", args->reference, "the original (.pc2, .mdd, .glb, .gltf): error heat map, side by side");
  cmd->add_option("--port", args->port, "port on 127.0.0.1 (default: a free one)");
  cmd->add_option("--viewer", args->viewer, "folder of the built viewer (default: see docs)");
  cmd->callback([&action, args] { action = [args] { return run_view(*args); }; });
}

}  // namespace meshseq::cli
