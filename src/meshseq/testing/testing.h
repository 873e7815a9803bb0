// Helpers for the test suite: temporary folders, the real data folder
// (../shared/data, absent on some machines: tests skip), running the CLI.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "meshseq/core/sequence.h"

namespace meshseq::testing {

// A fresh folder under the system temp dir, removed with its contents.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// The real data folder (MESHSEQ_DATA_DIR), or "" when it is absent.
std::string data_dir();
// Path of ../shared/data/<name>/<name>.<ext> style files, "" if absent.
std::string data_file(const std::string& relative);

// Skips the current test with a clear message when a data file is missing.
#define MESHSEQ_REQUIRE_DATA(var, relative)                                    \
  const std::string var = ::meshseq::testing::data_file(relative);             \
  if (var.empty()) {                                                           \
    GTEST_SKIP() << "real data not found: " << (relative)                      \
                 << " (set MESHSEQ_DATA_DIR to the folder of ../shared/data)"; \
  }

struct CommandResult {
  int exit_code = -1;  // -1 when killed by a signal
  std::string out;
  std::string err;
};
// Runs the meshseq CLI (MESHSEQ_BINARY) with arguments, capturing output.
CommandResult run_meshseq(const std::vector<std::string>& args);
// Runs an arbitrary argv.
CommandResult run_command(const std::vector<std::string>& argv);

std::vector<uint8_t> read_bytes(const std::string& path);
void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes);

// A small deterministic animated sequence: a grid of (nx x ny) vertices
// folded into a surface, moving smoothly; `frames` frames.
Sequence make_wave_sequence(uint32_t nx, uint32_t ny, uint32_t frames, uint32_t seed = 1);

// A sink that keeps every frame written to it, back to back.
using CollectSink = MemorySink;

}  // namespace meshseq::testing
