// Golden files (testdata/README.md): every testdata/v<N>/NAME.msq is decoded
// with `meshseq decode` and must give exactly its stored output: every
// coordinate bit for bit as NAME.expected.pc2 holds them, and the faces in
// the order and rotation of NAME.expected.obj (absent for a point cloud).
// `meshseq info` must read it too (it checks the optional model chunk, which
// decoders skip) and report the folder's version. The CLI is the interface because its contract is the
// stable one; the outputs are read back with the io readers, a mesh decoded
// to .glb (faces and frames in one file, bit-exact).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "meshseq/io/formats.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

namespace fs = std::filesystem;
using testing::run_meshseq;
using testing::TempDir;

struct Golden {
  unsigned version = 0;  // from the folder name v<N>
  fs::path msq;
  fs::path positions;  // NAME.expected.pc2; empty if missing
  fs::path faces;      // NAME.expected.obj; empty for a point cloud
  std::string id() const { return fmt::format("v{}_{}", version, msq.stem().string()); }
};

// How GoogleTest prints a parameter (also in the test's name for ctest).
void PrintTo(const Golden& g, std::ostream* os) { *os << g.msq.filename().string(); }

fs::path testdata_dir() { return MESHSEQ_TESTDATA_DIR; }

// Every .msq under testdata/v<N>/, sorted (version, name).
std::vector<Golden> find_goldens() {
  std::vector<Golden> found;
  std::error_code ec;
  for (const auto& folder : fs::directory_iterator(testdata_dir(), ec)) {
    const std::string name = folder.path().filename().string();
    const bool version_folder = name.size() > 1 && name.size() < 7 && name[0] == 'v' &&
                                std::all_of(name.begin() + 1, name.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!folder.is_directory() || !version_folder) continue;
    for (const auto& file : fs::directory_iterator(folder.path(), ec)) {
      if (file.path().extension() != ".msq") continue;
      Golden g;
      g.version = static_cast<unsigned>(std::stoul(name.substr(1)));
      g.msq = file.path();
      const fs::path stem = file.path().parent_path() / file.path().stem();
      if (fs::exists(stem.string() + ".expected.pc2")) g.positions = stem.string() + ".expected.pc2";
      if (fs::exists(stem.string() + ".expected.obj")) g.faces = stem.string() + ".expected.obj";
      found.push_back(g);
    }
  }
  std::sort(found.begin(), found.end(), [](const Golden& a, const Golden& b) { return a.id() < b.id(); });
  return found;
}

StatusOr<Sequence> read_sequence(const std::string& path, const std::string& mesh = "") {
  io::SourceOptions options;
  options.mesh_path = mesh;
  auto source = io::open_source(path, options);
  if (!source.ok()) return source.status();
  return read_all(**source);
}

// The first difference between two decoded sequences, or "" when they are
// identical (faces in order, coordinates as bit patterns: -0.0 is not 0.0).
std::string first_difference(const Sequence& want, const Sequence& got) {
  if (want.info.frame_count != got.info.frame_count || want.info.vertex_count != got.info.vertex_count) {
    return fmt::format("{} frames x {} vertices, expected {} x {}", got.info.frame_count, got.info.vertex_count,
                       want.info.frame_count, want.info.vertex_count);
  }
  const auto& wf = want.connectivity.triangles;
  const auto& gf = got.connectivity.triangles;
  if (wf.size() != gf.size()) return fmt::format("{} faces, expected {}", gf.size(), wf.size());
  for (size_t f = 0; f < wf.size(); ++f) {
    if (!(wf[f] == gf[f])) return fmt::format("face {} differs", f);
  }
  const size_t n = want.info.floats_per_frame();
  for (size_t i = 0; i < want.positions.size(); ++i) {
    if (std::bit_cast<uint32_t>(want.positions[i]) != std::bit_cast<uint32_t>(got.positions[i])) {
      return fmt::format("frame {} vertex {} axis {}: {:a}, expected {:a}", i / n, i % n / 3, "xyz"[i % 3],
                         got.positions[i], want.positions[i]);
    }
  }
  return {};
}

// What a golden file must satisfy; "" when it does. Used by the golden test
// and by the test that a changed byte is noticed.
std::string check_golden(const Golden& g, const std::string& msq, const TempDir& dir) {
  // The reserved preamble bytes 10-11, which no CRC covers and today's
  // decoder does not read, must be 0 (docs/FORMAT.md "File").
  const std::vector<uint8_t> bytes = testing::read_bytes(msq);
  if (bytes.size() < 12 || bytes[10] != 0 || bytes[11] != 0) return "reserved preamble bytes are not 0";
  const std::string out = dir.file(g.faces.empty() ? "decoded.pc2" : "decoded.glb");
  auto d = run_meshseq({"decode", "-i", msq, "-o", out, "-y"});
  if (d.exit_code != 0) return "decode failed: " + d.err;
  auto info = run_meshseq({"info", "-i", msq, "--json"});
  if (info.exit_code != 0) return "info failed: " + info.err;
  const auto version = nlohmann::json::parse(info.out)["version"].get<unsigned>();
  if (version != g.version) return fmt::format("format version {} in folder v{}", version, g.version);
  auto want = read_sequence(g.positions.string(), g.faces.string());
  if (!want.ok()) return "expected output unreadable: " + want.status().message();
  auto got = read_sequence(out);
  if (!got.ok()) return "decoded output unreadable: " + got.status().message();
  return first_difference(*want, *got);
}

class GoldenFile : public ::testing::TestWithParam<Golden> {};

TEST_P(GoldenFile, DecodesToItsStoredOutput) {
  const Golden& g = GetParam();
  ASSERT_FALSE(g.positions.empty()) << g.msq << " has no NAME.expected.pc2 next to it";
  TempDir dir;
  EXPECT_EQ(check_golden(g, g.msq.string(), dir), "") << g.msq;
}

// The premise of the golden files: a decoder that reads one byte of a file
// differently is noticed. Each chunk's CRC-32 catches any change within 4
// bytes of it, the optional model chunk's through `info`, the preamble (the
// reserved bytes by check_golden) and the trailer are checked exactly, and whatever a decoder read differently
// and still accepted would show in the output. Sampled positions (the
// first 16 bytes, then every 97th, and the last 12), each byte inverted.
TEST_P(GoldenFile, AnyChangedByteIsNoticed) {
  const Golden& g = GetParam();
  if (g.positions.empty()) GTEST_SKIP() << "no expected output (DecodesToItsStoredOutput fails)";
  TempDir dir;
  const std::vector<uint8_t> original = testing::read_bytes(g.msq.string());
  std::vector<size_t> positions;
  for (size_t i = 0; i < original.size(); ++i) {
    if (i < 16 || i % 97 == 0 || i + 12 >= original.size()) positions.push_back(i);
  }
  const std::string changed = dir.file("changed.msq");
  for (size_t i : positions) {
    std::vector<uint8_t> bytes = original;
    bytes[i] ^= 0xff;
    testing::write_bytes(changed, bytes);
    EXPECT_NE(check_golden(g, changed, dir), "") << g.msq << ": byte " << i << " inverted, not noticed";
  }
}

std::string golden_name(const ::testing::TestParamInfo<Golden>& info) {
  std::string id = info.param.id();
  std::replace_if(
      id.begin(), id.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return id;
}

INSTANTIATE_TEST_SUITE_P(Testdata, GoldenFile, ::testing::ValuesIn(find_goldens()), golden_name);

// Every expected output belongs to a golden file (a renamed .msq would
// otherwise leave its output untested).
TEST(GoldenFiles, EveryExpectedOutputHasItsFile) {
  std::error_code ec;
  for (const auto& entry : fs::recursive_directory_iterator(testdata_dir(), ec)) {
    const std::string name = entry.path().filename().string();
    const size_t dot = name.find(".expected.");
    if (dot == std::string::npos) continue;
    EXPECT_TRUE(fs::exists(entry.path().parent_path() / (name.substr(0, dot) + ".msq"))) << entry.path();
  }
}

// The version today's encoder writes has its golden files: a format change
// that bumps the version must add testdata/v<N>/ (testdata/make_golden.sh).
TEST(GoldenFiles, TheCurrentVersionHasGoldenFiles) {
  TempDir dir;
  Sequence s = make_sample_animation({.around = 6, .along = 5, .frames = 4});
  const std::string in = dir.file("in.glb"), msq = dir.file("in.msq");
  auto source = make_memory_source(s);
  auto sink = io::open_sink(in, s.info, &s.connectivity);
  ASSERT_TRUE(sink.ok());
  ASSERT_TRUE(copy_frames(*source, **sink).ok());
  auto e = run_meshseq({"encode", "-i", in, "-o", msq});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  auto info = run_meshseq({"info", "-i", msq, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const unsigned version = nlohmann::json::parse(info.out)["version"].get<unsigned>();
  const auto goldens = find_goldens();
  EXPECT_TRUE(std::any_of(goldens.begin(), goldens.end(), [&](const Golden& g) { return g.version == version; }))
      << "today's encoder writes format version " << version << " and testdata/v" << version
      << "/ holds no golden file: run testdata/make_golden.sh " << version << " (testdata/README.md)";
}

// docs/FORMAT.md "Compatibility": version 1 (never released) and versions
// newer than the decoder are refused with one line naming the version.
TEST(GoldenFiles, VersionsOutsideTheSupportedRangeAreRefusedByName) {
  const auto goldens = find_goldens();
  ASSERT_FALSE(goldens.empty());
  const Golden& newest = goldens.back();
  TempDir dir;
  std::vector<uint8_t> bytes = testing::read_bytes(newest.msq.string());
  for (unsigned version : {0u, 1u, newest.version + 1, 0xffffu}) {
    SCOPED_TRACE(version);
    bytes[8] = static_cast<uint8_t>(version & 0xff);
    bytes[9] = static_cast<uint8_t>(version >> 8);
    const std::string path = dir.file("v.msq");
    testing::write_bytes(path, bytes);
    auto d = run_meshseq({"decode", "-i", path, "-o", dir.file("out.pc2"), "-y"});
    EXPECT_EQ(d.exit_code, 1);
    EXPECT_EQ(std::count(d.err.begin(), d.err.end(), '\n'), 1) << d.err;
    EXPECT_NE(d.err.find("format version " + std::to_string(version)), std::string::npos) << d.err;
  }
}

}  // namespace
}  // namespace meshseq
