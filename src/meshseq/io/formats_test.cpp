// Format detection, the .msq branch, and the existing-output rules shared by
// every writer.
#include "meshseq/io/formats.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "meshseq/meshseq.h"
#include "meshseq/testing/testing.h"

namespace meshseq::io {
namespace {

using testing::TempDir;

TEST(Formats, FromTheName) {
  TempDir dir;
  std::filesystem::create_directory(dir.file("frames"));
  const std::pair<std::string, Format> cases[] = {
      {"a.pc2", Format::kPc2},
      {"A.PC2", Format::kPc2},
      {"x/a.mdd", Format::kMdd},
      {"a.obj", Format::kObj},
      {"a.gltf", Format::kGltf},
      {"a.glb", Format::kGlb},
      {"a.msq", Format::kMsq},
      {"f_%04d.obj", Format::kObjSequence},
      {"out/f%d.OBJ", Format::kObjSequence},
      {"new/", Format::kObjSequence},
      {dir.file("frames"), Format::kObjSequence},
  };
  for (const auto& [path, format] : cases) {
    auto f = format_from_path(path);
    ASSERT_TRUE(f.ok()) << path << ": " << f.status().message();
    EXPECT_EQ(*f, format) << path;
  }
  for (const std::string bad : {"a.txt", "noext", "f_%04d.pc2", ""}) {
    auto f = format_from_path(bad);
    EXPECT_FALSE(f.ok()) << bad;
    EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_NE(format_from_path("a.txt").status().message().find("cannot tell the format"), std::string::npos);
  EXPECT_STREQ(format_name(Format::kObjSequence), "OBJ sequence");
}

TEST(Formats, MsqReadsThroughTheDecoderAndIsWrittenOnlyByEncode) {
  TempDir dir;
  auto missing = open_source(dir.file("a.msq"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kIoError);
  Sequence s = testing::make_wave_sequence(4, 3, 5);
  auto memory = make_memory_source(s);
  ASSERT_TRUE(encode_file(*memory, {}, dir.file("a.msq")).ok());
  auto source = open_source(dir.file("a.msq"));
  ASSERT_TRUE(source.ok()) << source.status().message();
  EXPECT_EQ((*source)->info().frame_count, 5u);
  EXPECT_EQ((*source)->info().vertex_count, 12u);
  ASSERT_NE((*source)->connectivity(), nullptr);
  EXPECT_TRUE(same_faces(*(*source)->connectivity(), s.connectivity));
  auto sink = open_sink(dir.file("b.msq"), s.info, &s.connectivity);
  ASSERT_FALSE(sink.ok());
  EXPECT_NE(sink.status().message().find("meshseq encode"), std::string::npos);
}

TEST(Formats, AnExistingOutputIsRefusedBeforeAnyWorkAndKeptOnFailure) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(3, 3, 2);
  for (const char* name : {"o.pc2", "o.mdd", "o.glb", "o.gltf"}) {
    const std::string path = dir.file(name);
    testing::write_bytes(path, {1, 2, 3});
    EXPECT_EQ(check_sink_path(path).code(), StatusCode::kInvalidArgument) << name;
    auto refused = open_sink(path, s.info, &s.connectivity);
    ASSERT_FALSE(refused.ok()) << name;
    EXPECT_NE(refused.status().message().find("output exists (use -y to overwrite)"), std::string::npos);
    SinkOptions o;
    o.overwrite = true;
    EXPECT_TRUE(check_sink_path(path, o).ok());
    {
      auto sink = open_sink(path, s.info, &s.connectivity, o);
      ASSERT_TRUE(sink.ok()) << sink.status().message();
      ASSERT_TRUE((*sink)->write_frame(s.frame(0)).ok());
      // Not finished (a failed run): the old file is untouched.
    }
    EXPECT_EQ(testing::read_bytes(path), (std::vector<uint8_t>{1, 2, 3})) << name;
    auto sink = open_sink(path, s.info, &s.connectivity, o);
    ASSERT_TRUE(sink.ok());
    auto source = make_memory_source(s);
    ASSERT_TRUE(copy_frames(*source, **sink).ok()) << name;
    EXPECT_GT(testing::read_bytes(path).size(), 3u) << name;
  }
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator()), 4)
      << "temporary files left behind";
}

TEST(Formats, SinksCheckTheFramesTheyAreGiven) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(3, 3, 2);
  auto sink = open_sink(dir.file("o.pc2"), s.info, nullptr);
  ASSERT_TRUE(sink.ok());
  ASSERT_TRUE((*sink)->write_frame(s.frame(0)).ok());
  Status early = (*sink)->finish();
  EXPECT_FALSE(early.ok());
  EXPECT_NE(early.message().find("1 frames written, the header promises 2"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.pc2")));
  std::vector<float> wrong(5);
  EXPECT_EQ((*sink)->write_frame(wrong).code(), StatusCode::kInvalidArgument);
}

TEST(Formats, ReadFrameChecksItsArguments) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(3, 3, 2);
  auto sink = open_sink(dir.file("o.pc2"), s.info, nullptr);
  ASSERT_TRUE(sink.ok());
  auto mem = make_memory_source(s);
  ASSERT_TRUE(copy_frames(*mem, **sink).ok());
  auto source = open_source(dir.file("o.pc2"));
  ASSERT_TRUE(source.ok());
  std::vector<float> frame(27), small(3);
  EXPECT_EQ((*source)->read_frame(2, frame).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ((*source)->read_frame(0, small).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace meshseq::io
