// The public header's reading, writing and metrics (meshseq/meshseq.h's last
// sections), used as a user would; the test data comes from the suite's
// generator.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "meshseq/meshseq.h"
#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

using testing::TempDir;

bool same_bits(std::span<const float> a, std::span<const float> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size_bytes()) == 0;
}

std::vector<uint8_t> file_bytes(const std::string& path) { return testing::read_bytes(path); }

// Every format written from memory reads back bit for bit, with its faces
// where the format keeps them (a point cache takes them from an OBJ).
TEST(SequenceIo, EveryFormatWritesAndReadsBackExactly) {
  const Sequence s = testing::make_wave_sequence(6, 5, 7);
  TempDir dir;
  ASSERT_TRUE(
      write_sequence(dir.file("mesh.obj"), {1, 30, 0, 0}, std::span(s.positions).first(90), &s.connectivity).ok());
  struct Case {
    std::string path;
    bool faces_in_file;
  };
  const std::vector<Case> cases = {{"a.pc2", false}, {"a.mdd", false},  {"a.glb", true},
                                   {"a.gltf", true}, {"frames/", true}, {"p/f_%03d.obj", true}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.path);
    Status w = write_sequence(dir.file(c.path), s.info, s.positions, &s.connectivity);
    ASSERT_TRUE(w.ok()) << w.message();
    ReadOptions o;
    if (!c.faces_in_file) o.mesh_path = dir.file("mesh.obj");
    StatusOr<SequenceData> r = read_sequence(dir.file(c.path), o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->info.frame_count, s.info.frame_count);
    EXPECT_EQ(r->info.vertex_count, s.info.vertex_count);
    EXPECT_TRUE(same_bits(r->positions, s.positions));
    ASSERT_TRUE(r->connectivity.has_value());
    EXPECT_EQ(r->connectivity->triangles, s.connectivity.triangles);
  }
  // Without a mesh a point cache has no faces.
  StatusOr<SequenceData> bare = read_sequence(dir.file("a.pc2"));
  ASSERT_TRUE(bare.ok()) << bare.status().message();
  EXPECT_FALSE(bare->connectivity.has_value());
  // A single OBJ is one frame.
  StatusOr<SequenceData> one = read_sequence(dir.file("mesh.obj"));
  ASSERT_TRUE(one.ok()) << one.status().message();
  EXPECT_EQ(one->info.frame_count, 1u);
  EXPECT_TRUE(same_bits(one->positions, std::span(s.positions).first(90)));
}

// A .msq reads as its decoded frames, frame by frame through open_sequence()
// and whole through read_sequence().
TEST(SequenceIo, MsqReadsAsDecoded) {
  const Sequence s = testing::make_wave_sequence(7, 6, 20);
  TempDir dir;
  EncodeOptions o;
  o.gof = 8;
  o.transform = TemporalTransform::kLifting;
  o.levels = 3;
  std::vector<float> recon;
  auto encoded = encode_file(s.info, s.positions, s.connectivity.triangles, o, dir.file("w.msq"), false, &recon);
  ASSERT_TRUE(encoded.ok()) << encoded.status().message();
  StatusOr<SequenceData> r = read_sequence(dir.file("w.msq"));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(same_bits(r->positions, recon));
  ASSERT_TRUE(r->connectivity.has_value());
  EXPECT_EQ(r->connectivity->triangles.size(), s.connectivity.triangles.size());

  auto source = open_sequence(dir.file("w.msq"));
  ASSERT_TRUE(source.ok()) << source.status().message();
  std::vector<float> frame((*source)->info().floats_per_frame());
  ASSERT_TRUE((*source)->read_frame(13, frame).ok());
  EXPECT_TRUE(same_bits(frame, std::span(recon).subspan(13 * frame.size(), frame.size())));
}

TEST(SequenceIo, ClearErrors) {
  const Sequence s = testing::make_wave_sequence(4, 4, 3);
  TempDir dir;
  // Missing file, unknown extension: the path is named.
  StatusOr<SequenceData> missing = read_sequence(dir.file("none.pc2"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kIoError);
  EXPECT_NE(missing.status().message().find("none.pc2"), std::string::npos) << missing.status().message();
  EXPECT_EQ(read_sequence(dir.file("x.txt")).status().code(), StatusCode::kInvalidArgument);

  // A truncated point cache names the file and the frame.
  ASSERT_TRUE(write_sequence(dir.file("t.pc2"), s.info, s.positions, nullptr).ok());
  std::vector<uint8_t> bytes = file_bytes(dir.file("t.pc2"));
  bytes.resize(bytes.size() - 10);
  testing::write_bytes(dir.file("t.pc2"), bytes);
  StatusOr<SequenceData> truncated = read_sequence(dir.file("t.pc2"));
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.status().message().find("t.pc2"), std::string::npos) << truncated.status().message();

  // Wrong sizes, .msq as an output, formats that need faces.
  EXPECT_EQ(write_sequence(dir.file("w.pc2"), s.info, std::span(s.positions).first(5), nullptr).code(),
            StatusCode::kInvalidArgument);
  EXPECT_FALSE(write_sequence(dir.file("w.msq"), s.info, s.positions, &s.connectivity).ok());
  EXPECT_FALSE(std::filesystem::exists(dir.file("w.msq")));
  EXPECT_FALSE(write_sequence(dir.file("w.glb"), s.info, s.positions, nullptr).ok());
  EXPECT_FALSE(std::filesystem::exists(dir.file("w.glb")));
}

// An existing output is refused (and left as it was) unless overwrite.
TEST(SequenceIo, ExistingOutputKeptUnlessOverwrite) {
  const Sequence s = testing::make_wave_sequence(4, 4, 3);
  TempDir dir;
  const std::string path = dir.file("o.mdd");
  testing::write_bytes(path, {1, 2, 3});
  Status refused = write_sequence(path, s.info, s.positions, nullptr);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(file_bytes(path), (std::vector<uint8_t>{1, 2, 3}));
  WriteOptions o;
  o.overwrite = true;
  ASSERT_TRUE(write_sequence(path, s.info, s.positions, nullptr, o).ok());
  auto back = read_sequence(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_TRUE(same_bits(back->positions, s.positions));
}

// Notes (here: a mesh given for a format with its own faces) go to the
// callback, not to stderr.
TEST(SequenceIo, NotesGoToTheCallback) {
  const Sequence s = testing::make_wave_sequence(4, 4, 3);
  TempDir dir;
  ASSERT_TRUE(write_sequence(dir.file("a.glb"), s.info, s.positions, &s.connectivity).ok());
  std::vector<std::string> notes;
  ReadOptions o;
  o.mesh_path = dir.file("unused.obj");
  o.note = [&notes](const std::string& n) { notes.push_back(n); };
  ASSERT_TRUE(read_sequence(dir.file("a.glb"), o).ok());
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("unused.obj"), std::string::npos) << notes[0];
}

// The metrics from memory equal those of the sources, and known
// differences give known values.
TEST(Metrics, FromMemoryAndFromSources) {
  const Sequence s = testing::make_wave_sequence(5, 5, 4);
  std::vector<float> shifted = s.positions;
  for (size_t i = 0; i < shifted.size(); i += 3) shifted[i] += 0.125f;
  auto same = compare(s.info, s.positions, s.positions);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->kg_error_percent, 0.0);
  EXPECT_EQ(same->rmse, 0.0);
  EXPECT_TRUE(std::isinf(same->psnr_db));

  auto e = compare(s.info, s.positions, shifted);
  ASSERT_TRUE(e.ok()) << e.status().message();
  EXPECT_NEAR(e->rmse, 0.125, 1e-6);
  EXPECT_NEAR(e->max_abs_error, 0.125, 1e-6);
  EXPECT_GT(e->kg_error_percent, 0.0);

  TempDir dir;
  ASSERT_TRUE(write_sequence(dir.file("r.pc2"), s.info, s.positions, nullptr).ok());
  ASSERT_TRUE(write_sequence(dir.file("t.pc2"), s.info, shifted, nullptr).ok());
  auto r = open_sequence(dir.file("r.pc2"));
  auto t = open_sequence(dir.file("t.pc2"));
  ASSERT_TRUE(r.ok() && t.ok());
  auto from_sources = compare(**r, **t);
  ASSERT_TRUE(from_sources.ok()) << from_sources.status().message();
  EXPECT_EQ(from_sources->kg_error_percent, e->kg_error_percent);
  EXPECT_EQ(from_sources->rmse, e->rmse);
  EXPECT_EQ(from_sources->max_abs_error, e->max_abs_error);
  EXPECT_EQ(from_sources->psnr_db, e->psnr_db);

  EXPECT_EQ(compare(s.info, s.positions, std::span(shifted).first(6)).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(compare({0, 5, 0, 0}, {}, {}).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace meshseq
