// PC2 and MDD: layouts, bit-exact round trips, and every malformed header.
#include <gtest/gtest.h>

#include <cstring>

#include "meshseq/core/byte_io.h"
#include "meshseq/io/formats.h"
#include "meshseq/testing/testing.h"

namespace meshseq::io {
namespace {

using testing::make_wave_sequence;
using testing::TempDir;

bool same_bits(std::span<const float> a, std::span<const float> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size_bytes()) == 0;
}

std::vector<uint8_t> pc2_bytes(int32_t points, int32_t samples, std::span<const float> floats, int32_t version = 1,
                               const char* magic = "POINTCACHE2") {
  ByteWriter w;
  w.write_bytes(magic, 12);  // includes the terminating NUL
  w.write_le<int32_t>(version);
  w.write_le<int32_t>(points);
  w.write_le<float>(0.0f);
  w.write_le<float>(1.0f);
  w.write_le<int32_t>(samples);
  for (float f : floats) w.write_le(f);
  return w.bytes();
}

std::vector<uint8_t> mdd_bytes(int32_t frames, int32_t vertices, std::span<const float> times,
                               std::span<const float> floats) {
  ByteWriter w;
  w.write_be<int32_t>(frames);
  w.write_be<int32_t>(vertices);
  for (float t : times) w.write_be(t);
  for (float f : floats) w.write_be(f);
  return w.bytes();
}

Status write_sequence(const Sequence& s, const std::string& path, bool overwrite = false) {
  auto source = make_memory_source(s);
  SinkOptions o;
  o.overwrite = overwrite;
  MESHSEQ_ASSIGN_OR_RETURN(auto sink, open_sink(path, s.info, &s.connectivity, o));
  return copy_frames(*source, *sink);
}

TEST(Pc2, RoundTripsBitExactWithTheDocumentedLayout) {
  TempDir dir;
  Sequence s = make_wave_sequence(7, 5, 9);
  s.info.start_time = 3;
  const std::string path = dir.file("a.pc2");
  ASSERT_TRUE(write_sequence(s, path).ok());
  std::vector<uint8_t> bytes = testing::read_bytes(path);
  ASSERT_EQ(bytes.size(), 32u + 12u * 35 * 9);
  EXPECT_EQ(std::memcmp(bytes.data(), "POINTCACHE2\0", 12), 0);
  ByteReader r(bytes);
  ASSERT_TRUE(r.skip(12));
  int32_t version, points, samples;
  float start, rate;
  ASSERT_TRUE(r.read_le(&version) && r.read_le(&points) && r.read_le(&start) && r.read_le(&rate) &&
              r.read_le(&samples));
  EXPECT_EQ(version, 1);
  EXPECT_EQ(points, 35);
  EXPECT_EQ(start, 3.0f);
  EXPECT_EQ(rate, 1.0f);
  EXPECT_EQ(samples, 9);

  auto source = open_source(path);
  ASSERT_TRUE(source.ok()) << source.status().message();
  EXPECT_EQ((*source)->connectivity(), nullptr);  // no --mesh
  EXPECT_EQ((*source)->info().start_time, 3.0);
  EXPECT_EQ((*source)->info().frame_rate, 0.0);  // PC2 stores no seconds
  auto back = read_all(**source);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(same_bits(back->positions, s.positions));
  // Random access, out of order.
  std::vector<float> frame(s.info.floats_per_frame());
  ASSERT_TRUE((*source)->read_frame(6, frame).ok());
  EXPECT_TRUE(same_bits(frame, s.frame(6)));
  ASSERT_TRUE((*source)->read_frame(1, frame).ok());
  EXPECT_TRUE(same_bits(frame, s.frame(1)));
}

TEST(Pc2, TakesItsFacesFromTheMeshAndChecksTheVertexCount) {
  TempDir dir;
  Sequence s = make_wave_sequence(4, 3, 2);
  ASSERT_TRUE(write_sequence(s, dir.file("a.pc2")).ok());
  ASSERT_TRUE(write_sequence(make_wave_sequence(4, 3, 1), dir.file("mesh.obj")).ok());
  ASSERT_TRUE(write_sequence(make_wave_sequence(5, 3, 1), dir.file("other.obj")).ok());
  SourceOptions o;
  o.mesh_path = dir.file("mesh.obj");
  auto source = open_source(dir.file("a.pc2"), o);
  ASSERT_TRUE(source.ok()) << source.status().message();
  ASSERT_NE((*source)->connectivity(), nullptr);
  EXPECT_EQ(*(*source)->connectivity(), s.connectivity);

  o.mesh_path = dir.file("other.obj");
  auto bad = open_source(dir.file("a.pc2"), o);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("the mesh has 15 vertices but"), std::string::npos) << bad.status().message();
  EXPECT_NE(bad.status().message().find("a.pc2 has 12 per frame"), std::string::npos);
}

struct BadFile {
  std::string name;
  std::vector<uint8_t> bytes;
  StatusCode code;
  std::string message;
};

void expect_refused(const BadFile& b) {
  TempDir dir;
  const std::string path = dir.file(b.name);
  testing::write_bytes(path, b.bytes);
  auto source = open_source(path);
  ASSERT_FALSE(source.ok()) << b.name;
  EXPECT_EQ(source.status().code(), b.code) << source.status().message();
  EXPECT_NE(source.status().message().find(b.message), std::string::npos) << source.status().message();
  EXPECT_EQ(source.status().message().rfind(path, 0), 0u) << "names the file";
}

TEST(Pc2, RefusesMalformedHeadersBeforeAllocating) {
  std::vector<float> one_frame(6, 1.0f);
  std::vector<uint8_t> truncated = pc2_bytes(2, 3, std::vector<float>(14, 1.0f));
  std::vector<uint8_t> trailing = pc2_bytes(2, 1, one_frame);
  trailing.push_back(0);
  const BadFile cases[] = {
      {"short.pc2", {'P', 'O', 'I'}, StatusCode::kTruncated, "a PC2 header needs 32 bytes"},
      {"magic.pc2", pc2_bytes(2, 1, one_frame, 1, "POINTCACHE3"), StatusCode::kCorrupt, "not a PC2 file"},
      {"version.pc2", pc2_bytes(2, 1, one_frame, 2), StatusCode::kUnsupported, "PC2 version 2"},
      {"negative.pc2", pc2_bytes(-2, 1, one_frame), StatusCode::kCorrupt, "negative vertex count -2 at offset 16"},
      {"negframes.pc2", pc2_bytes(2, -1, one_frame), StatusCode::kCorrupt, "negative frame count -1 at offset 28"},
      // 3 frames of 2 vertices need 72 bytes, 56 are there: frame 2 incomplete.
      {"truncated.pc2", truncated, StatusCode::kTruncated,
       "truncated: the header promises 3 frames of 2 vertices (104 bytes), the file has 88 "
       "(frame 2 is incomplete)"},
      // Absurd counts: 2^31-1 x 2^31-1 vertices are refused by size, not allocated.
      {"absurd.pc2", pc2_bytes(INT32_MAX, INT32_MAX, one_frame), StatusCode::kTruncated, "more than 2^64"},
      {"trailing.pc2", trailing, StatusCode::kCorrupt, "1 unexpected bytes after the last frame"},
      {"empty.pc2", pc2_bytes(2, 0, {}), StatusCode::kCorrupt, "empty sequence: no frames"},
      {"novertex.pc2", pc2_bytes(0, 5, {}), StatusCode::kCorrupt, "empty sequence: no vertices"},
  };
  for (const BadFile& b : cases) expect_refused(b);
}

TEST(Mdd, RoundTripsBitExactInBigEndianWithTimes) {
  TempDir dir;
  Sequence s = make_wave_sequence(6, 4, 5);
  s.info.frame_rate = 30;
  const std::string path = dir.file("a.mdd");
  ASSERT_TRUE(write_sequence(s, path).ok());
  std::vector<uint8_t> bytes = testing::read_bytes(path);
  ASSERT_EQ(bytes.size(), 8u + 4u * 5 + 12u * 24 * 5);  // the plain layout
  ByteReader r(bytes);
  int32_t frames, vertices;
  float t0, t1;
  ASSERT_TRUE(r.read_be(&frames) && r.read_be(&vertices) && r.read_be(&t0) && r.read_be(&t1));
  EXPECT_EQ(frames, 5);
  EXPECT_EQ(vertices, 24);
  EXPECT_EQ(t0, 0.0f);
  EXPECT_EQ(t1, static_cast<float>(1.0 / 30));
  auto source = open_source(path);
  ASSERT_TRUE(source.ok()) << source.status().message();
  EXPECT_EQ((*source)->info().frame_rate, 30.0);
  auto back = read_all(**source);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(same_bits(back->positions, s.positions));
}

TEST(Mdd, SkipsBlendersExtraRestPoseBlock) {
  // Blender writes times for 2 frames, then a rest pose, then the 2 frames.
  const std::vector<float> times{0.0f, 0.04f};
  const std::vector<float> rest{9, 9, 9}, f0{1, 2, 3}, f1{4, 5, 6};
  std::vector<float> blocks;
  for (const auto* b : {&rest, &f0, &f1}) blocks.insert(blocks.end(), b->begin(), b->end());
  TempDir dir;
  testing::write_bytes(dir.file("b.mdd"), mdd_bytes(2, 1, times, blocks));
  auto source = open_source(dir.file("b.mdd"));
  ASSERT_TRUE(source.ok()) << source.status().message();
  ASSERT_EQ((*source)->info().frame_count, 2u);
  EXPECT_EQ((*source)->info().frame_rate, 25.0);
  std::vector<float> frame(3);
  ASSERT_TRUE((*source)->read_frame(0, frame).ok());
  EXPECT_EQ(frame, f0);
  ASSERT_TRUE((*source)->read_frame(1, frame).ok());
  EXPECT_EQ(frame, f1);
}

TEST(Mdd, IrregularTimesGiveNoFrameRate) {
  TempDir dir;
  testing::write_bytes(dir.file("c.mdd"), mdd_bytes(3, 1, std::vector<float>{0, 1, 3}, std::vector<float>(9, 0.5f)));
  auto source = open_source(dir.file("c.mdd"));
  ASSERT_TRUE(source.ok());
  EXPECT_EQ((*source)->info().frame_rate, 0.0);
  EXPECT_EQ((*source)->info().start_time, 0.0);
}

TEST(Mdd, RefusesMalformedFiles) {
  const std::vector<float> t2{0, 1};
  const BadFile cases[] = {
      {"short.mdd", {0, 0, 0}, StatusCode::kTruncated, "an MDD header needs 8 bytes"},
      {"negative.mdd", mdd_bytes(-1, 3, {}, {}), StatusCode::kCorrupt, "negative frame count -1 at offset 0"},
      {"negverts.mdd", mdd_bytes(2, -3, t2, {}), StatusCode::kCorrupt, "negative vertex count -3 at offset 4"},
      {"times.mdd", mdd_bytes(1000, 3, t2, {}), StatusCode::kTruncated, "1000 frame times need 4000 bytes at offset 8"},
      {"truncated.mdd", mdd_bytes(2, 1, t2, std::vector<float>(4, 0.0f)), StatusCode::kTruncated,
       "(frame 1 is incomplete)"},
      {"absurd.mdd", mdd_bytes(2, INT32_MAX, t2, std::vector<float>(4, 0.0f)), StatusCode::kTruncated,
       "frames of 2147483647 vertices"},
      {"size.mdd", mdd_bytes(2, 1, t2, std::vector<float>(7, 0.0f)), StatusCode::kCorrupt,
       "match neither the MDD layout"},
      {"empty.mdd", mdd_bytes(0, 4, {}, {}), StatusCode::kCorrupt, "empty sequence: no frames"},
  };
  for (const BadFile& b : cases) expect_refused(b);
}

TEST(PointCache, NanOrInfiniteCoordinatesNameFrameAndVertex) {
  TempDir dir;
  std::vector<float> floats(2 * 2 * 3, 0.5f);
  floats[6 + 4] = std::nanf("");  // frame 1, vertex 1, y
  testing::write_bytes(dir.file("nan.pc2"), pc2_bytes(2, 2, floats));
  floats[6 + 4] = 0.5f;
  floats[2] = -INFINITY;  // frame 0, vertex 0, z
  testing::write_bytes(dir.file("inf.mdd"), mdd_bytes(2, 2, std::vector<float>{0, 1}, floats));

  auto nan = open_source(dir.file("nan.pc2"));
  ASSERT_TRUE(nan.ok());
  std::vector<float> frame(6);
  EXPECT_TRUE((*nan)->read_frame(0, frame).ok());
  Status s = (*nan)->read_frame(1, frame);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_EQ(s.message(), dir.file("nan.pc2") + ": frame 1: vertex 1: y is NaN");

  auto inf = open_source(dir.file("inf.mdd"));
  ASSERT_TRUE(inf.ok());
  s = (*inf)->read_frame(0, frame);
  EXPECT_EQ(s.message(), dir.file("inf.mdd") + ": frame 0: vertex 0: z is infinite");
}

}  // namespace
}  // namespace meshseq::io
