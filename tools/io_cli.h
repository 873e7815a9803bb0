// Helpers shared by the I/O commands (convert, info, eval). Header-only so
// that tools/CMakeLists.txt needs no change.
#pragma once

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "cli.h"
#include "meshseq/io/formats.h"

namespace meshseq::cli {

// A path whose name tells no format is a usage error (exit 2); returns that
// exit status, or nullopt when the format is known.
inline std::optional<int> usage_if_no_format(const std::string& path) {
  StatusOr<io::Format> f = io::format_from_path(path);
  if (!f.ok()) return usage_error(f.status().message());
  return std::nullopt;
}

// JSON has no infinity: an infinite metric (identical sequences) is null.
inline nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The input options every I/O command takes.
struct InputOptions {
  std::string mesh;
  std::optional<uint32_t> start_number;

  void add_to(CLI::App* cmd) {
    cmd->add_option("--mesh", mesh, "OBJ giving the faces of a point cache (.pc2, .mdd)");
    cmd->add_option("--start-number", start_number,
                    "first frame number of an input pattern such as f_%04d.obj "
                    "(default: 0 if that file exists, else 1)");
  }
  // With `caches_only`, --mesh goes to point caches only (eval's two inputs
  // share the option; the other one carries its own faces). Otherwise the
  // library notes that it ignores --mesh for formats with faces.
  io::SourceOptions for_input(const std::string& path, bool caches_only = false) const {
    io::SourceOptions o;
    StatusOr<io::Format> f = io::format_from_path(path);
    const bool cache = !f.ok() || *f == io::Format::kPc2 || *f == io::Format::kMdd;
    if (cache || !caches_only) o.mesh_path = mesh;
    o.start_number = start_number;
    return o;
  }
};

}  // namespace meshseq::cli
