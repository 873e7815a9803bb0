#include "meshseq/io/obj.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

namespace meshseq::io {
namespace {

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

TEST(ObjParse, ReadsEveryFaceSyntaxAndSkipsTheRest) {
  const std::string text =
      "# a comment\r\n"
      "mtllib x.mtl\n"
      "o thing\n"
      "v 0 0 0\n"
      "v 1 0 0 1.0\n"          // w ignored
      "v 1 1 0 0.5 0.5 0.5\n"  // vertex colour ignored
      "  v\t0 1 0   # trailing comment\r\n"
      "vt 0.5 0.5\n"
      "vn 0 0 1\n"
      "g group\n"
      "usemtl m\n"
      "s off\n"
      "f 1 2 3\n"
      "f 1/1/1 2/2/2 3/3/3\n"
      "f 1//1 3//1 4//1\n"
      "f 1/1 2/1 3/1\n"
      "f -4 -3 -2\n"  // relative: vertices 1, 2, 3
      "f 1 2 3 4\n"   // quad: two triangles (fan)
      "l 1 2\n";
  ObjMesh mesh;
  Status s = parse_obj(text, "t.obj", &mesh);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(mesh.vertex_count(), 4u);
  EXPECT_EQ(mesh.positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
  std::vector<Triangle> want{{0, 1, 2}, {0, 1, 2}, {0, 2, 3}, {0, 1, 2}, {0, 1, 2}, {0, 1, 2}, {0, 2, 3}};
  EXPECT_EQ(mesh.triangles, want);
  EXPECT_EQ(mesh.polygons_triangulated, 1u);
}

TEST(ObjParse, SkipsAByteOrderMark) {
  ObjMesh mesh;
  ASSERT_TRUE(parse_obj("\xEF\xBB\xBFv 1 2 3\n", "t", &mesh).ok());
  EXPECT_EQ(mesh.positions, (std::vector<float>{1, 2, 3}));
}

TEST(ObjParse, RelativeIndicesCountFromTheVerticesSoFar) {
  ObjMesh mesh;
  ASSERT_TRUE(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nf -1 -2 -3\n", "t", &mesh).ok());
  EXPECT_EQ(mesh.triangles, (std::vector<Triangle>{{0, 1, 2}, {3, 2, 1}}));
}

TEST(ObjParse, RoundsDecimalTextOnceToTheNearestFloat) {
  // 1 + 2^-24 is the midpoint between 1 and the next float 1 + 2^-23. The
  // text is a hair above it, so the nearest float is 1 + 2^-23. Going through
  // double first would land exactly on the midpoint and round to even: 1.0.
  ObjMesh mesh;
  ASSERT_TRUE(parse_obj("v 1.00000005960464477539062500001 0.26256031800000001 -1e-3\n", "t", &mesh).ok());
  EXPECT_EQ(mesh.positions[0], std::nextafter(1.0f, 2.0f));
  EXPECT_EQ(mesh.positions[1], 0.262560318f);
  EXPECT_EQ(mesh.positions[2], -0.001f);
}

TEST(ObjParse, WrittenTextReadsBackBitExact) {
  // Random finite bit patterns (subnormals included) plus the awkward ones.
  std::mt19937 rng(7);
  std::vector<float> xyz{0.0f, -0.0f, 1e-45f, -1.17549435e-38f, 3.40282347e38f, 0.1f, 1.0f / 3, 16777217.0f, -2.5e-20f};
  while (xyz.size() < 3000) {
    uint32_t u = rng();
    float f;
    std::memcpy(&f, &u, 4);
    if (std::isfinite(f)) xyz.push_back(f);
  }
  Connectivity c;
  c.vertex_count = static_cast<uint32_t>(xyz.size() / 3);
  c.triangles = {{0, 1, 2}, {2, 1, 999}};
  std::string text;
  append_obj_text(xyz, c, "header", &text);
  ObjMesh mesh;
  Status s = parse_obj(text, "t", &mesh);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(mesh.positions.size(), xyz.size());
  for (size_t i = 0; i < xyz.size(); ++i) {
    ASSERT_EQ(bits(mesh.positions[i]), bits(xyz[i])) << i << ": " << xyz[i];
  }
  EXPECT_EQ(mesh.triangles, c.triangles);
}

struct BadObj {
  const char* name;
  const char* text;
  const char* message;  // expected in the error
};

class ObjParseErrors : public ::testing::TestWithParam<BadObj> {};

TEST_P(ObjParseErrors, NameTheLine) {
  ObjMesh mesh;
  Status s = parse_obj(GetParam().text, "bad.obj", &mesh);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_NE(s.message().find(GetParam().message), std::string::npos) << s.message();
  EXPECT_EQ(s.message().rfind("bad.obj: ", 0), 0u) << s.message();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ObjParseErrors,
    ::testing::Values(BadObj{"MissingVertex", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
                             "line 4: face references vertex 4 but the file has 3 vertices"},
                      BadObj{"IndexZero", "v 0 0 0\nf 0 1 1\n", "line 2: vertex index 0"},
                      BadObj{"RelativeTooFar", "v 0 0 0\nv 0 0 0\nf -1 -2 -3\n",
                             "line 3: relative index -3 but only 2"},
                      BadObj{"BadCoordinate", "v 0 0 0\nv 1 x 0\n", "line 2: bad coordinate 'x'"},
                      BadObj{"TrailingGarbage", "v 0 0 0\nv 1 2.5q 0\n", "line 2: bad coordinate '2.5q'"},
                      BadObj{"TwoCoordinates", "v 1 2\n", "line 1: 'v' needs 3 coordinates, found 2"},
                      BadObj{"OutOfRange", "v 1e39 0 0\n", "line 1: coordinate '1e39' is outside the float32 range"},
                      BadObj{"TwoCornerFace", "v 0 0 0\nv 0 0 0\nf 1 2\n", "line 3: face with 2 vertices"},
                      BadObj{"BadIndex", "v 0 0 0\nf a b c\n", "line 2: bad vertex index 'a'"}),
    [](const ::testing::TestParamInfo<BadObj>& p) { return std::string(p.param.name); });

TEST(ObjParse, UnderflowIsZeroNotAnError) {
  ObjMesh mesh;
  ASSERT_TRUE(parse_obj("v 1e-50 -1e-50 1e-40\n", "t", &mesh).ok());
  EXPECT_EQ(bits(mesh.positions[0]), bits(0.0f));
  EXPECT_EQ(bits(mesh.positions[1]), bits(-0.0f));
  EXPECT_EQ(mesh.positions[2], 1e-40f);
}

}  // namespace
}  // namespace meshseq::io
