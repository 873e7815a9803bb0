// `meshseq encode -o X.glb|X.gltf` end to end: the summary line, the report,
// the file read back by eval, info and convert, and the refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "meshseq/io/formats.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

using testing::run_meshseq;
using testing::TempDir;

std::string write_sample(const TempDir& dir) {
  Sequence s = make_sample_animation({16, 12, 40});
  const std::string path = dir.file("in.pc2");
  auto src = make_memory_source(s);
  auto sink = io::open_sink(path, s.info, &s.connectivity);
  EXPECT_TRUE(sink.ok());
  EXPECT_TRUE(copy_frames(*src, **sink).ok());
  const std::string obj = dir.file("in.obj");
  Sequence first = s;
  first.info.frame_count = 1;
  first.positions.resize(s.info.floats_per_frame());
  auto one = make_memory_source(first);
  auto obj_sink = io::open_sink(obj, first.info, &first.connectivity);
  EXPECT_TRUE(obj_sink.ok());
  EXPECT_TRUE(copy_frames(*one, **obj_sink).ok());
  return path;
}

TEST(EncodeGltfCli, EncodesReportsAndReadsBack) {
  TempDir dir;
  const std::string in = write_sample(dir), mesh = dir.file("in.obj");
  for (const char* name : {"out.glb", "out.gltf"}) {
    const std::string out = dir.file(name), report = dir.file(std::string(name) + ".json");
    auto e = run_meshseq({"encode", "-i", in, "--mesh", mesh, "-o", out, "--kg", "0.5", "-r", report});
    ASSERT_EQ(e.exit_code, 0) << e.err;
    EXPECT_EQ(std::count(e.out.begin(), e.out.end(), '\n'), 1) << e.out;
    for (const char* word :
         {"bytes", "bpvf", "smaller than float32", "KG error", "morph targets in 1 range", "meshopt"}) {
      EXPECT_NE(e.out.find(word), std::string::npos) << word << " in " << e.out;
    }
    auto j = nlohmann::json::parse(testing::read_bytes(report));
    EXPECT_EQ(j["format"], "gltf-basis");
    EXPECT_EQ(j["frames"], 40);
    EXPECT_EQ(j["bytes"].get<uint64_t>(), testing::read_bytes(out).size());
    EXPECT_EQ(j["gltf_compression"], "meshopt");
    ASSERT_EQ(j["ranges"].size(), 1u);
    EXPECT_NEAR(j["kg_error_percent"].get<double>(), 0.5, 0.025);
    // eval reads the file as a viewer plays it: the encoder's figure.
    auto ev = run_meshseq({"eval", "-i", in, "--mesh", mesh, "-t", out, "--json"});
    ASSERT_EQ(ev.exit_code, 0) << ev.err;
    EXPECT_DOUBLE_EQ(nlohmann::json::parse(ev.out)["kg_error_percent"].get<double>(),
                     j["kg_error_percent"].get<double>());
    auto info = run_meshseq({"info", "-i", out, "--json"});
    ASSERT_EQ(info.exit_code, 0) << info.err;
    auto ij = nlohmann::json::parse(info.out);
    EXPECT_EQ(ij["frames"], 40);
    EXPECT_EQ(ij["frame_rate"], 25.0);
    EXPECT_EQ(ij["bytes"], j["bytes"]);
    auto c = run_meshseq({"convert", "-i", out, "-o", dir.file(std::string(name) + ".pc2")});
    ASSERT_EQ(c.exit_code, 0) << c.err;
  }
}

TEST(EncodeGltfCli, EachCompressionModeAndTheRateTarget) {
  TempDir dir;
  const std::string in = write_sample(dir), mesh = dir.file("in.obj");
  for (const char* mode : {"meshopt", "quantize", "none"}) {
    const std::string out = dir.file(std::string(mode) + ".glb");
    auto e = run_meshseq({"encode", "-i", in, "--mesh", mesh, "-o", out, "--bpvf", "12", "--gltf-compression", mode});
    ASSERT_EQ(e.exit_code, 0) << e.err;
    const double bpvf = 8.0 * testing::read_bytes(out).size() / (40.0 * 16 * 12);
    EXPECT_LE(bpvf, 12 * 1.01) << mode;
    EXPECT_NE(e.out.find(mode), std::string::npos) << e.out;
  }
}

TEST(EncodeGltfCli, Refusals) {
  TempDir dir;
  const std::string in = write_sample(dir), mesh = dir.file("in.obj"), out = dir.file("x.glb");
  // glTF-only options with a .msq output, and a bad mode: usage errors.
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "--mesh", mesh, "-o", dir.file("x.msq"), "--normals"}).exit_code, 2);
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "--mesh", mesh, "-o", out, "--gltf-compression", "draco"}).exit_code, 2);
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "--mesh", mesh, "-o", out, "--gltf-targets", "0"}).exit_code, 2);
  // No faces: one error line.
  auto nf = run_meshseq({"encode", "-i", in, "-o", out});
  EXPECT_EQ(nf.exit_code, 1);
  EXPECT_EQ(std::count(nf.err.begin(), nf.err.end(), '\n'), 1) << nf.err;
  EXPECT_NE(nf.err.find("needs faces"), std::string::npos) << nf.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  // An existing output is kept without -y.
  testing::write_bytes(out, {1, 2, 3});
  auto ex = run_meshseq({"encode", "-i", in, "--mesh", mesh, "-o", out, "--kg", "1"});
  EXPECT_EQ(ex.exit_code, 1) << ex.err;
  EXPECT_EQ(testing::read_bytes(out), (std::vector<uint8_t>{1, 2, 3}));
  // Other outputs are still refused as before.
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "--mesh", mesh, "-o", dir.file("x.pc2")}).exit_code, 2);
}

}  // namespace
}  // namespace meshseq
