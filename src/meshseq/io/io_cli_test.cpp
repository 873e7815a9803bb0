// The convert, info and eval commands as a user runs them: output, exit
// status (0 ok, 1 error, 2 usage) and the one error line for each kind of bad
// input.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "meshseq/core/byte_io.h"
#include "meshseq/io/formats.h"
#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::run_meshseq;
using testing::TempDir;

std::vector<uint8_t> pc2_bytes(int32_t points, int32_t samples, const std::vector<float>& floats,
                               const char* magic = "POINTCACHE2") {
  ByteWriter w;
  w.write_bytes(magic, 12);
  w.write_le<int32_t>(1);
  w.write_le<int32_t>(points);
  w.write_le<float>(0.0f);
  w.write_le<float>(1.0f);
  w.write_le<int32_t>(samples);
  for (float f : floats) w.write_le(f);
  return w.bytes();
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

void write_sequence(const Sequence& s, const std::string& path) {
  auto source = make_memory_source(s);
  auto sink = io::open_sink(path, s.info, &s.connectivity);
  ASSERT_TRUE(sink.ok()) << sink.status().message();
  ASSERT_TRUE(copy_frames(*source, **sink).ok());
}

// A failure: exit 1 and exactly one line "meshseq: ..." holding `message`.
void expect_error(const CommandResult& r, const std::string& message) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("meshseq: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(Cli, InfoPrintsTheSequenceAndItsJson) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(5, 4, 3);
  write_sequence(s, dir.file("w.pc2"));
  write_sequence(testing::make_wave_sequence(5, 4, 1), dir.file("w.obj"));
  CommandResult r = run_meshseq({"info", "-i", dir.file("w.pc2"), "--mesh", dir.file("w.obj")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("format      PC2\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames      3\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("vertices    20\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("faces       24\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("raw size    720 bytes"), std::string::npos) << r.out;

  r = run_meshseq({"info", "-i", dir.file("w.pc2"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["format"], "PC2");
  EXPECT_EQ(j["frames"], 3);
  EXPECT_EQ(j["vertices"], 20);
  EXPECT_TRUE(j["faces"].is_null());  // no --mesh
  EXPECT_EQ(j["raw_bytes"], 720);
  EXPECT_EQ(j["bytes"], 32 + 720);
  EXPECT_TRUE(j["frame_rate"].is_null());
  // The bounding box covers every frame.
  float lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < s.positions.size(); i += 3) {
    lo = std::min(lo, s.positions[i]);
    hi = std::max(hi, s.positions[i]);
  }
  EXPECT_EQ(j["bbox_min"][0].get<double>(), lo);
  EXPECT_EQ(j["bbox_max"][0].get<double>(), hi);
}

TEST(Cli, ConvertThenEvalFindsNoError) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(6, 6, 4);
  write_sequence(s, dir.file("in.glb"));
  CommandResult r = run_meshseq({"convert", "-i", dir.file("in.glb"), "-o", dir.file("out.mdd")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_meshseq({"eval", "-i", dir.file("in.glb"), "-t", dir.file("out.mdd"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["vertices"], 36);
  EXPECT_EQ(j["kg_error_percent"], 0.0);
  EXPECT_EQ(j["rmse"], 0.0);
  EXPECT_EQ(j["max_abs_error"], 0.0);
  EXPECT_TRUE(j["psnr_db"].is_null());  // infinite

  // A perturbed test sequence: a positive, finite error.
  Sequence t = s;
  t.positions[4] += 0.01f;
  write_sequence(t, dir.file("t.pc2"));
  r = run_meshseq({"eval", "-i", dir.file("in.glb"), "-t", dir.file("t.pc2")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("KG error       "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max abs error  "), std::string::npos) << r.out;
  r = run_meshseq({"eval", "-i", dir.file("in.glb"), "-t", dir.file("t.pc2"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["max_abs_error"].get<double>(), 0.01, 1e-6);
  EXPECT_GT(j["kg_error_percent"].get<double>(), 0.0);
  EXPECT_TRUE(j["psnr_db"].is_number());
}

TEST(Cli, UsageErrorsExitWith2) {
  TempDir dir;
  EXPECT_EQ(run_meshseq({"info"}).exit_code, 2);                            // no -i
  EXPECT_EQ(run_meshseq({"convert", "-i", "a.pc2"}).exit_code, 2);          // no -o
  EXPECT_EQ(run_meshseq({"eval", "-i", "a.pc2", "--bogus"}).exit_code, 2);  // unknown option
  CommandResult r = run_meshseq({"convert", "-i", "a.pc2", "-o", dir.file("out.xyz")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot tell the format"), std::string::npos) << r.err;
  EXPECT_EQ(run_meshseq({"info", "-i", "noextension"}).exit_code, 2);
}

TEST(Cli, EveryKindOfBadInputIsOneLineAndExit1) {
  TempDir dir;
  const std::vector<float> frame(6, 0.5f);
  testing::write_bytes(dir.file("trunc.pc2"), pc2_bytes(2, 3, std::vector<float>(10, 0.5f)));
  testing::write_bytes(dir.file("magic.pc2"), pc2_bytes(2, 1, frame, "POINTCACHE1"));
  testing::write_bytes(dir.file("neg.pc2"), pc2_bytes(-5, 1, frame));
  testing::write_bytes(dir.file("absurd.pc2"), pc2_bytes(1 << 30, 1 << 30, frame));
  testing::write_bytes(dir.file("empty.pc2"), pc2_bytes(2, 0, {}));
  std::vector<float> nan = frame;
  nan[3] = std::nanf("");
  testing::write_bytes(dir.file("nan.pc2"), pc2_bytes(2, 1, nan));
  write_text(dir.file("face.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 9\n");
  write_text(dir.file("two.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 2\n");
  fs::create_directory(dir.file("seq"));
  write_text(dir.file("seq/a1.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write_text(dir.file("seq/a2.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 2\n");
  fs::create_directory(dir.file("none"));
  testing::write_bytes(dir.file("bad.glb"), {'g', 'l', 'T', 'F', 2, 0, 0, 0, 99, 0, 0, 0});

  expect_error(run_meshseq({"info", "-i", dir.file("trunc.pc2")}),
               dir.file("trunc.pc2") + ": truncated: the header promises 3 frames");
  expect_error(run_meshseq({"info", "-i", dir.file("magic.pc2")}), "not a PC2 file");
  expect_error(run_meshseq({"info", "-i", dir.file("neg.pc2")}), "negative vertex count -5 at offset 16");
  expect_error(run_meshseq({"info", "-i", dir.file("absurd.pc2")}),
               "the header promises 1073741824 frames of 1073741824 vertices");
  expect_error(run_meshseq({"info", "-i", dir.file("empty.pc2")}), "empty sequence: no frames");
  expect_error(run_meshseq({"info", "-i", dir.file("nan.pc2")}), dir.file("nan.pc2") + ": frame 0: vertex 1: x is NaN");
  expect_error(run_meshseq({"info", "-i", dir.file("face.obj")}),
               "face.obj: line 5: face references vertex 9 but the file has 3 vertices");
  expect_error(run_meshseq({"info", "-i", dir.file("seq")}), "a2.obj (frame 1): 2 vertices, but the first frame");
  expect_error(run_meshseq({"info", "-i", dir.file("none")}), "the folder holds no .obj files");
  expect_error(run_meshseq({"info", "-i", dir.file("missing.pc2")}), "cannot open");
  expect_error(run_meshseq({"info", "-i", dir.file("bad.glb")}),
               "the GLB header (offset 8) says 99 bytes, the file has 12");
  expect_error(run_meshseq({"info", "-i", dir.file("nan.pc2"), "--mesh", dir.file("face.obj")}), "face.obj: line 5");
  expect_error(run_meshseq({"info", "-i", dir.file("trunc.pc2"), "--mesh", dir.file("two.obj")}),
               "trunc.pc2: truncated");
  expect_error(run_meshseq({"info", "-i", dir.file("x.msq")}), "x.msq: cannot open");
  // Mismatched mesh: the vertex counts differ.
  write_sequence(testing::make_wave_sequence(2, 2, 2), dir.file("good.pc2"));
  expect_error(run_meshseq({"info", "-i", dir.file("good.pc2"), "--mesh", dir.file("two.obj")}),
               "the mesh has 2 vertices but");
  // eval of sequences of different sizes.
  write_sequence(testing::make_wave_sequence(2, 2, 3), dir.file("longer.pc2"));
  expect_error(run_meshseq({"eval", "-i", dir.file("good.pc2"), "-t", dir.file("longer.pc2")}),
               "the sequences differ in size: reference 2 frames of 4 vertices, test 3 frames");
  // Faces needed for OBJ output but not given.
  expect_error(run_meshseq({"convert", "-i", dir.file("good.pc2"), "-o", dir.file("out/")}),
               "OBJ output needs faces: give the connectivity with --mesh");
  EXPECT_FALSE(fs::exists(dir.file("out")));
}

TEST(Cli, ConvertRefusesAnExistingOutputWithoutY) {
  TempDir dir;
  write_sequence(testing::make_wave_sequence(3, 3, 2), dir.file("a.pc2"));
  testing::write_bytes(dir.file("b.mdd"), {7, 7});
  CommandResult r = run_meshseq({"convert", "-i", dir.file("a.pc2"), "-o", dir.file("b.mdd")});
  expect_error(r, "b.mdd: output exists (use -y to overwrite)");
  EXPECT_EQ(testing::read_bytes(dir.file("b.mdd")), (std::vector<uint8_t>{7, 7}));
  // Refused before reading: even a broken input gives the output error.
  testing::write_bytes(dir.file("broken.pc2"), {1});
  r = run_meshseq({"convert", "-i", dir.file("broken.pc2"), "-o", dir.file("b.mdd")});
  expect_error(r, "output exists");
  // A failed conversion with -y leaves the old output as it was.
  r = run_meshseq({"convert", "-i", dir.file("broken.pc2"), "-o", dir.file("b.mdd"), "-y"});
  expect_error(r, "broken.pc2: truncated");
  EXPECT_EQ(testing::read_bytes(dir.file("b.mdd")), (std::vector<uint8_t>{7, 7}));
  r = run_meshseq({"convert", "-i", dir.file("a.pc2"), "-o", dir.file("b.mdd"), "-y"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::read_bytes(dir.file("b.mdd")).size(), 8u + 8 + 12 * 9 * 2);
}

TEST(Cli, PolygonsAreTriangulatedWithOneNote) {
  TempDir dir;
  write_text(dir.file("quad.obj"), "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  CommandResult r = run_meshseq({"info", "-i", dir.file("quad.obj"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["faces"], 2);
  EXPECT_EQ(r.err,
            "meshseq: note: " + dir.file("quad.obj") + ": 1 polygon of more than 3 vertices triangulated as fans\n");
}

}  // namespace
}  // namespace meshseq
