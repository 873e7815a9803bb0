// OBJ sequences: folder and pattern naming, consistency checks between
// frames, and the staged writer.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "meshseq/io/formats.h"
#include "meshseq/testing/testing.h"

namespace meshseq::io {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// A triangle whose first x coordinate is `x`, so frames can be told apart.
std::string triangle(float x, const char* faces = "f 1 2 3\n") {
  return fmt::format("v {} 0 0\nv 1 0 0\nv 0 1 0\n{}", x, faces);
}

std::vector<float> first_x_of_every_frame(FrameSource& s) {
  std::vector<float> xs, frame(s.info().floats_per_frame());
  for (uint32_t k = 0; k < s.info().frame_count; ++k) {
    Status st = s.read_frame(k, frame);
    EXPECT_TRUE(st.ok()) << st.message();
    xs.push_back(frame[0]);
  }
  return xs;
}

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(ObjSequence, FolderFramesComeInNaturalOrderOfTheirNumbers) {
  TempDir dir;
  fs::create_directory(dir.file("seq"));
  write_text(dir.file("seq/f_10.obj"), triangle(10));
  write_text(dir.file("seq/f_2.obj"), triangle(2));
  write_text(dir.file("seq/f_1.obj"), triangle(1));
  write_text(dir.file("seq/F_003.OBJ"), triangle(3));  // case of the extension ignored
  write_text(dir.file("seq/notes.txt"), "not a frame");
  auto source = open_source_described(dir.file("seq"));
  ASSERT_TRUE(source.ok()) << source.status().message();
  EXPECT_EQ(source->format, Format::kObjSequence);
  // Natural order compares the numbers: F_003 sorts by its letters first
  // ('F' < 'f'), then f_1 < f_2 < f_10.
  EXPECT_EQ(first_x_of_every_frame(*source->source), (std::vector<float>{3, 1, 2, 10}));
}

TEST(ObjSequence, PatternCountsUpFromZeroOrOneOrTheStartNumber) {
  TempDir dir;
  for (int k = 1; k <= 3; ++k) write_text(dir.file(fmt::format("f_{:04d}.obj", k)), triangle(k));
  const std::string pattern = dir.file("f_%04d.obj");
  auto from_one = open_source(pattern);
  ASSERT_TRUE(from_one.ok()) << from_one.status().message();
  EXPECT_EQ(first_x_of_every_frame(**from_one), (std::vector<float>{1, 2, 3}));

  write_text(dir.file("f_0000.obj"), triangle(0));
  auto from_zero = open_source(pattern);
  ASSERT_TRUE(from_zero.ok());
  EXPECT_EQ(first_x_of_every_frame(**from_zero), (std::vector<float>{0, 1, 2, 3}));

  SourceOptions o;
  o.start_number = 2;
  auto from_two = open_source(pattern, o);
  ASSERT_TRUE(from_two.ok());
  EXPECT_EQ(first_x_of_every_frame(**from_two), (std::vector<float>{2, 3}));

  o.start_number = 7;
  auto missing = open_source(pattern, o);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("f_0007.obj does not exist (start number 7)"), std::string::npos)
      << missing.status().message();
}

TEST(ObjSequence, AGapInThePatternIsAnError) {
  TempDir dir;
  write_text(dir.file("f1.obj"), triangle(1));
  write_text(dir.file("f3.obj"), triangle(3));
  auto source = open_source(dir.file("f%d.obj"));
  ASSERT_FALSE(source.ok());
  EXPECT_NE(source.status().message().find("f2.obj is missing but"), std::string::npos) << source.status().message();
}

TEST(ObjSequence, EveryFrameMustMatchTheFirst) {
  TempDir dir;
  fs::create_directory(dir.file("v"));
  write_text(dir.file("v/a1.obj"), triangle(1));
  write_text(dir.file("v/a2.obj"), triangle(2) + "v 5 5 5\n");
  auto vertices = open_source(dir.file("v"));
  ASSERT_TRUE(vertices.ok());
  std::vector<float> frame(9);
  Status s = (*vertices)->read_frame(1, frame);
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_NE(s.message().find("a2.obj (frame 1): 4 vertices, but the first frame"), std::string::npos) << s.message();

  fs::create_directory(dir.file("f"));
  write_text(dir.file("f/a1.obj"), triangle(1));
  write_text(dir.file("f/a2.obj"), triangle(2, "f 1 3 2\n"));
  auto faces = open_source(dir.file("f"));
  ASSERT_TRUE(faces.ok());
  s = (*faces)->read_frame(1, frame);
  EXPECT_NE(s.message().find("a2.obj (frame 1): faces differ from the first frame"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("triangle 1 is 1 2 3 there, 1 3 2 here"), std::string::npos);
}

TEST(ObjSequence, EmptyOrMissingFoldersAreErrors) {
  TempDir dir;
  fs::create_directory(dir.file("empty"));
  write_text(dir.file("empty/readme.txt"), "x");
  auto empty = open_source(dir.file("empty"));
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("the folder holds no .obj files"), std::string::npos);
  auto missing = open_source(dir.file("nothing/"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kIoError);
  auto pattern = open_source(dir.file("none_%03d.obj"));
  ASSERT_FALSE(pattern.ok());
  EXPECT_NE(pattern.status().message().find("neither"), std::string::npos);
}

Status write_sequence(const Sequence& s, const std::string& path, SinkOptions o = {}) {
  auto source = make_memory_source(s);
  MESHSEQ_ASSIGN_OR_RETURN(auto sink, open_sink(path, s.info, &s.connectivity, o));
  return copy_frames(*source, *sink);
}

void expect_same(const Sequence& a, FrameSource& b) {
  auto back = read_all(b);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->connectivity, a.connectivity);
  ASSERT_EQ(back->positions.size(), a.positions.size());
  EXPECT_EQ(std::memcmp(back->positions.data(), a.positions.data(), a.positions.size() * 4), 0);
}

TEST(ObjSequenceWriter, FolderAndPatternRoundTripBitExact) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(6, 5, 4);
  ASSERT_TRUE(write_sequence(s, dir.file("new/deeper/")).ok());
  EXPECT_EQ(names_in(dir.file("new/deeper")),
            (std::vector<std::string>{"frame_0001.obj", "frame_0002.obj", "frame_0003.obj", "frame_0004.obj"}));
  auto folder = open_source(dir.file("new/deeper"));
  ASSERT_TRUE(folder.ok());
  expect_same(s, **folder);

  ASSERT_TRUE(write_sequence(s, dir.file("p/cow_%02d.obj")).ok());
  EXPECT_EQ(names_in(dir.file("p")),
            (std::vector<std::string>{"cow_01.obj", "cow_02.obj", "cow_03.obj", "cow_04.obj"}));
  auto pattern = open_source(dir.file("p/cow_%02d.obj"));
  ASSERT_TRUE(pattern.ok());
  expect_same(s, **pattern);
}

TEST(ObjSequenceWriter, RefusesAnExistingSequenceAndReplacesItWithOverwrite) {
  TempDir dir;
  Sequence longer = testing::make_wave_sequence(3, 3, 5, 1);
  Sequence shorter = testing::make_wave_sequence(3, 3, 2, 2);
  ASSERT_TRUE(write_sequence(longer, dir.file("f_%d.obj")).ok());
  const auto before = testing::read_bytes(dir.file("f_1.obj"));

  Status refused = write_sequence(shorter, dir.file("f_%d.obj"));
  EXPECT_EQ(refused.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(refused.message().find("output exists"), std::string::npos) << refused.message();
  EXPECT_EQ(testing::read_bytes(dir.file("f_1.obj")), before);
  EXPECT_EQ(check_sink_path(dir.file("f_%d.obj")).code(), StatusCode::kInvalidArgument);

  SinkOptions o;
  o.overwrite = true;
  ASSERT_TRUE(write_sequence(shorter, dir.file("f_%d.obj"), o).ok());
  // The old frames 3..5 are gone, so the pattern reads back as the new sequence.
  EXPECT_EQ(names_in(dir.path().string()), (std::vector<std::string>{"f_1.obj", "f_2.obj"}));
  auto back = open_source(dir.file("f_%d.obj"));
  ASSERT_TRUE(back.ok());
  expect_same(shorter, **back);

  // Same for a folder: refused without -y, replaced with it.
  ASSERT_TRUE(write_sequence(longer, dir.file("d/")).ok());  // new folders end in /
  EXPECT_EQ(write_sequence(shorter, dir.file("d")).code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(write_sequence(shorter, dir.file("d"), o).ok());
  auto folder = open_source(dir.file("d"));
  ASSERT_TRUE(folder.ok());
  expect_same(shorter, **folder);
}

TEST(ObjSequenceWriter, AnUnfinishedSinkLeavesNothingBehind) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(3, 3, 3);
  {
    auto sink = open_sink(dir.file("out/"), s.info, &s.connectivity);
    ASSERT_TRUE(sink.ok());
    ASSERT_TRUE((*sink)->write_frame(s.frame(0)).ok());
    // Destroyed without finish(): as if the run had failed.
  }
  {
    auto sink = open_sink(dir.file("sub/g_%03d.obj"), s.info, &s.connectivity);
    ASSERT_TRUE(sink.ok());
    ASSERT_TRUE((*sink)->write_frame(s.frame(0)).ok());
  }
  EXPECT_TRUE(names_in(dir.path().string()).empty()) << names_in(dir.path().string())[0];
}

TEST(ObjSequenceWriter, NeedsFacesAndOneFramePerSingleObj) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(3, 3, 2);
  auto no_faces = open_sink(dir.file("out/"), s.info, nullptr);
  ASSERT_FALSE(no_faces.ok());
  EXPECT_NE(no_faces.status().message().find("needs faces"), std::string::npos);
  auto single = open_sink(dir.file("one.obj"), s.info, &s.connectivity);
  ASSERT_FALSE(single.ok());
  EXPECT_NE(single.status().message().find("holds one frame but the sequence has 2"), std::string::npos);
}

}  // namespace
}  // namespace meshseq::io
