// The glTF basis files' formats as the reader sees them: EXT_meshopt_compression
// streams (libmeshoptimizer's decoder behind our checks), the EXPONENTIAL
// filter's words, and hostile files — buffers, views, accessors, streams,
// animations and node trees that lie — each refused with one line naming
// the file.
#include "meshseq/io/gltf_morph.h"

#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "meshseq/basis/gltf_basis.h"
#include "meshseq/io/formats.h"
#include "meshseq/io/gltf_meshopt.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"

namespace meshseq::io {
namespace {

using internal::MeshoptFilter;
using internal::MeshoptMode;
using nlohmann::json;
using testing::TempDir;

TEST(GltfMeshopt, ExponentialWordsAreExactOnAPowerOfTwoGrid) {
  // Column 0 on a grid of 2^-10, column 1 on 2^3 with a large value,
  // column 2 arbitrary floats (rounded to 23-bit mantissas of its largest).
  std::vector<float> values;
  for (int r = 0; r < 40; ++r) {
    values.push_back(static_cast<float>(std::ldexp(r * 37 - 700, -10)));
    values.push_back(static_cast<float>(8.0 * (r * r - 900)));
    values.push_back(static_cast<float>(std::sin(r) * 1e3));
  }
  const std::vector<uint32_t> words = internal::encode_exp_columns(values, 3);
  std::vector<uint32_t> library = words;
  meshopt_decodeFilterExp(library.data(), 40, 12);
  for (size_t i = 0; i < values.size(); ++i) {
    float decoded;
    std::memcpy(&decoded, &library[i], 4);
    // The filter's definition: 2^e m, e the top byte, m the 24-bit rest.
    const int32_t e = static_cast<int32_t>(words[i]) >> 24, m = static_cast<int32_t>(words[i] << 8) >> 8;
    ASSERT_EQ(decoded, std::ldexp(float(m), e)) << i;
    if (i % 3 != 2) {
      ASSERT_EQ(decoded, values[i]) << i;  // on its grid: exact
    } else {
      ASSERT_NEAR(decoded, values[i], std::fabs(values[i]) * 1e-6 + 1e-3) << i;
    }
  }
  // One exponent per column: a constant top byte (which the codec stores in
  // no bits).
  for (size_t i = 3; i < words.size(); ++i) ASSERT_EQ(words[i] >> 24, words[i % 3] >> 24);
}

TEST(GltfMeshopt, RefusesWhatTheLibraryWouldAssertOn) {
  std::vector<uint8_t> out(64);
  const std::vector<uint8_t> junk(16, 0xa0);
  struct Case {
    size_t count, stride;
    MeshoptMode mode;
    MeshoptFilter filter;
    const char* message;
  };
  const Case cases[] = {
      {16, 4, MeshoptMode::kAttributes, MeshoptFilter::kNone, "does not decode"},
      {32, 2, MeshoptMode::kAttributes, MeshoptFilter::kNone, "ATTRIBUTES byteStride 2"},
      {8, 8, MeshoptMode::kAttributes, MeshoptFilter::kNone, "does not decode"},
      {16, 4, MeshoptMode::kTriangles, MeshoptFilter::kNone, "not a multiple of 3"},
      {8, 8, MeshoptMode::kIndices, MeshoptFilter::kNone, "index byteStride 8"},
      {16, 4, MeshoptMode::kIndices, MeshoptFilter::kExponential, "filter on index data"},
      {16, 4, MeshoptMode::kAttributes, MeshoptFilter::kQuaternion, "filter with byteStride 4"},
  };
  for (const Case& c : cases) {
    Status s = internal::meshopt_decode(junk, c.count, c.stride, c.mode, c.filter,
                                        std::span<uint8_t>(out.data(), c.count * c.stride), "x.glb: buffer view 1");
    ASSERT_FALSE(s.ok()) << c.message;
    EXPECT_EQ(s.code(), StatusCode::kCorrupt);
    EXPECT_NE(s.message().find(c.message), std::string::npos) << s.message();
    EXPECT_EQ(s.message().rfind("x.glb: buffer view 1: ", 0), 0u) << s.message();
  }
  // A good stream whose EXPONENTIAL words have an exponent beyond +-100.
  std::vector<uint32_t> words(16, (uint32_t{120} << 24) | 5u);
  const std::vector<uint8_t> encoded =
      internal::meshopt_encode_attributes({reinterpret_cast<const uint8_t*>(words.data()), words.size() * 4}, 16, 4);
  Status s = internal::meshopt_decode(encoded, 16, 4, MeshoptMode::kAttributes, MeshoptFilter::kExponential, out,
                                      "x.glb: buffer view 2");
  EXPECT_EQ(s.code(), StatusCode::kCorrupt);
  EXPECT_NE(s.message().find("exponent 120"), std::string::npos) << s.message();
  // And decoded with a sane exponent.
  words.assign(16, (uint32_t{static_cast<uint8_t>(int8_t{-3})} << 24) | 5u);
  const std::vector<uint8_t> good =
      internal::meshopt_encode_attributes({reinterpret_cast<const uint8_t*>(words.data()), words.size() * 4}, 16, 4);
  ASSERT_TRUE(
      internal::meshopt_decode(good, 16, 4, MeshoptMode::kAttributes, MeshoptFilter::kExponential, out, "x").ok());
  float f;
  std::memcpy(&f, out.data(), 4);
  EXPECT_EQ(f, 5.0f / 8.0f);
}

// A .glb as JSON and BIN, to edit and write back.
struct Glb {
  json gltf;
  std::vector<uint8_t> bin;

  static Glb parse(const std::vector<uint8_t>& b) {
    uint32_t json_length, bin_length;
    std::memcpy(&json_length, b.data() + 12, 4);
    Glb g;
    g.gltf = json::parse(b.begin() + 20, b.begin() + 20 + json_length);
    const size_t at = 20 + json_length;
    if (at < b.size()) {
      std::memcpy(&bin_length, b.data() + at, 4);
      g.bin.assign(b.begin() + at + 8, b.begin() + at + 8 + bin_length);
    }
    return g;
  }
  std::vector<uint8_t> bytes() const {
    std::string text = gltf.dump();
    while (text.size() % 4) text += ' ';
    std::vector<uint8_t> out;
    auto put32 = [&](uint32_t x) {
      for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(x >> (8 * i)));
    };
    put32(0x46546C67);
    put32(2);
    put32(static_cast<uint32_t>(20 + text.size() + 8 + bin.size()));
    put32(static_cast<uint32_t>(text.size()));
    put32(0x4E4F534A);
    out.insert(out.end(), text.begin(), text.end());
    put32(static_cast<uint32_t>(bin.size()));
    put32(0x004E4942);
    out.insert(out.end(), bin.begin(), bin.end());
    return out;
  }
  // The first buffer view of an accessor used as `semantic` in mesh 0's targets or attributes.
  size_t target_view() const {
    return gltf["accessors"][size_t(gltf["meshes"][0]["primitives"][0]["targets"][0]["POSITION"])]["bufferView"];
  }
};

std::vector<uint8_t> basis_file(GltfCompression c, uint32_t range_frames = 512) {
  static const Sequence s = make_sample_animation({16, 24, 40});
  basis::GltfBasisOptions o;
  o.compression = c;
  o.target_kg = 0.5;
  o.max_range_frames = range_frames;
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  auto r = basis::encode_gltf_basis(*src, true, o, &bytes);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return bytes;
}

// Opening (and reading every frame of) `bytes` as `name` fails with `code`
// and one line that starts with the path and holds `message`.
void expect_refused(const TempDir& dir, const std::string& name, const std::vector<uint8_t>& bytes, StatusCode code,
                    const std::string& message) {
  const std::string path = dir.file(name);
  testing::write_bytes(path, bytes);
  Status status;
  auto s = open_source(path);
  if (!s.ok()) {
    status = s.status();
  } else {
    std::vector<float> xyz((*s)->info().floats_per_frame());
    for (uint32_t k = 0; k < (*s)->info().frame_count && status.ok(); ++k) status = (*s)->read_frame(k, xyz);
  }
  ASSERT_FALSE(status.ok()) << name;
  EXPECT_EQ(status.code(), code) << name << ": " << status.message();
  EXPECT_NE(status.message().find(message), std::string::npos) << name << ": " << status.message();
  EXPECT_EQ(status.message().rfind(path, 0), 0u) << status.message();
  EXPECT_EQ(status.message().find('\n'), std::string::npos) << status.message();
}

TEST(GltfHostile, LyingMeshoptViewsAndStreams) {
  TempDir dir;
  const std::vector<uint8_t> good = basis_file(GltfCompression::kMeshopt);
  ASSERT_TRUE(open_gltf_bytes(good, true, "good.glb").ok());
  const Glb base = Glb::parse(good);
  const size_t tv = base.target_view();
  auto ext = [&](Glb& g) -> json& { return g.gltf["bufferViews"][tv]["extensions"]["EXT_meshopt_compression"]; };
  auto edited = [&](auto&& edit) {
    Glb g = base;
    edit(g);
    return g.bytes();
  };
  expect_refused(dir, "long.glb", edited([&](Glb& g) { ext(g)["byteLength"] = g.bin.size() * 2; }),
                 StatusCode::kCorrupt, "overrun buffer 0");
  expect_refused(dir, "count.glb", edited([&](Glb& g) { ext(g)["count"] = int(ext(g)["count"]) + 1; }),
                 StatusCode::kCorrupt, "elements of 4 bytes for a view of");
  expect_refused(dir, "short.glb", edited([&](Glb& g) { ext(g)["byteLength"] = int(ext(g)["byteLength"]) / 2; }),
                 StatusCode::kCorrupt, "does not decode");
  expect_refused(dir, "header.glb", edited([&](Glb& g) { g.bin[size_t(ext(g)["byteOffset"])] = 0xff; }),
                 StatusCode::kCorrupt, "does not decode");
  expect_refused(dir, "mode.glb", edited([&](Glb& g) { ext(g)["mode"] = "WHATEVER"; }), StatusCode::kCorrupt,
                 "no valid \"mode\"");
  expect_refused(dir, "filter.glb", edited([&](Glb& g) { ext(g)["filter"] = "QUATERNION"; }), StatusCode::kCorrupt,
                 "filter with byteStride");
  expect_refused(dir, "negative.glb", edited([&](Glb& g) { ext(g)["byteOffset"] = -4; }), StatusCode::kCorrupt,
                 "is not a non-negative integer");
  expect_refused(dir, "source.glb", edited([&](Glb& g) { ext(g)["buffer"] = 1; }), StatusCode::kCorrupt,
                 "a fallback buffer without data");
  expect_refused(dir, "plain.glb",
                 edited([&](Glb& g) { g.gltf["bufferViews"][tv]["extensions"].erase("EXT_meshopt_compression"); }),
                 StatusCode::kCorrupt, "a fallback without data, and is not compressed");
  expect_refused(dir, "fallback.glb", edited([&](Glb& g) { g.gltf["buffers"][1]["byteLength"] = 16; }),
                 StatusCode::kCorrupt, "overruns fallback buffer 1 of 16 bytes");
  expect_refused(dir, "nouri.glb", edited([&](Glb& g) { g.gltf["buffers"][1].erase("extensions"); }),
                 StatusCode::kCorrupt, "buffer 1 has no uri (only buffer 0 can be the GLB's BIN chunk)");
  expect_refused(dir, "accessor.glb", edited([&](Glb& g) {
                   json& a =
                       g.gltf["accessors"][size_t(g.gltf["meshes"][0]["primitives"][0]["targets"][0]["POSITION"])];
                   a["byteOffset"] = 1 << 24;
                 }),
                 StatusCode::kCorrupt, "needs");
  expect_refused(dir, "budget.glb", edited([&](Glb& g) {
                   // A view claiming 2^31 zero bytes: beyond what the file may decode to.
                   json& v = g.gltf["bufferViews"][tv];
                   v["byteLength"] = uint64_t{1} << 31;
                   ext(g)["count"] = uint64_t{1} << 29;
                   g.gltf["buffers"][1]["byteLength"] = uint64_t{1} << 32;
                 }),
                 StatusCode::kLimitExceeded, "decode to more than");
}

TEST(GltfHostile, LyingAnimationsAndNodes) {
  TempDir dir;
  const Glb one = Glb::parse(basis_file(GltfCompression::kQuantize));
  const Glb ranges = Glb::parse(basis_file(GltfCompression::kQuantize, 16));
  ASSERT_GT(ranges.gltf["meshes"].size(), 1u);
  auto edited = [&](const Glb& from, auto&& edit) {
    Glb g = from;
    edit(g);
    return g.bytes();
  };
  expect_refused(dir, "frames.glb",
                 edited(one, [](Glb& g) { g.gltf["animations"][0]["extras"]["meshseq"]["frames"] = 1e9; }),
                 StatusCode::kLimitExceeded, "claims 1000000000 frames");
  expect_refused(dir, "rate.glb",
                 edited(one, [](Glb& g) { g.gltf["animations"][0]["extras"]["meshseq"]["frameRate"] = -2; }),
                 StatusCode::kCorrupt, "extras.meshseq needs frames >= 1 and frameRate > 0");
  expect_refused(dir, "times.glb",
                 edited(one,
                        [](Glb& g) {
                          // The first key time after the second.
                          const json& a = g.gltf["accessors"][size_t(g.gltf["animations"][0]["samplers"][0]["input"])];
                          const json& v = g.gltf["bufferViews"][size_t(a["bufferView"])];
                          const float late = 1e6f;
                          std::memcpy(&g.bin[size_t(v["byteOffset"]) + size_t(a.value("byteOffset", 0))], &late, 4);
                        }),
                 StatusCode::kCorrupt, "times must be finite and increasing");
  expect_refused(dir, "shown.glb",
                 edited(ranges,
                        [](Glb& g) {
                          json channels = json::array();
                          for (const json& c : g.gltf["animations"][0]["channels"]) {
                            if (c["target"]["path"] != "scale") channels.push_back(c);
                          }
                          g.gltf["animations"][0]["channels"] = channels;
                          for (json& n : g.gltf["nodes"]) n.erase("scale");
                        }),
                 StatusCode::kCorrupt, "are both shown");
  expect_refused(dir, "hidden.glb",
                 edited(ranges,
                        [](Glb& g) {
                          json channels = json::array();
                          for (const json& c : g.gltf["animations"][0]["channels"]) {
                            if (c["target"]["path"] != "scale") channels.push_back(c);
                          }
                          g.gltf["animations"][0]["channels"] = channels;
                          for (json& n : g.gltf["nodes"]) {
                            if (n.contains("children")) n["scale"] = {0, 0, 0};
                          }
                        }),
                 StatusCode::kCorrupt, "no mesh node is shown");
  expect_refused(dir, "loop.glb", edited(one, [](Glb& g) { g.gltf["nodes"][0]["children"] = {0}; }),
                 StatusCode::kCorrupt, "loops");
  expect_refused(dir, "weights.glb",
                 edited(one,
                        [](Glb& g) {
                          json& a = g.gltf["accessors"][size_t(g.gltf["animations"][0]["samplers"][0]["output"])];
                          a["count"] = int(a["count"]) - 1;
                        }),
                 StatusCode::kCorrupt, "the weights accessor has");
}

TEST(GltfHostile, AGltfBufferWithoutUriMustBeAMeshoptFallback) {
  TempDir dir;
  const std::string path = dir.file("nouri.gltf");
  std::ofstream(path) << R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12}],"meshes":[]})";
  auto s = open_source(path);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("buffer 0 has no uri"), std::string::npos) << s.status().message();
}

TEST(GltfMorph, EveryModeRoundTripsAsGltfAndGlb) {
  // The same asset in .glb and .gltf reads back to the same frames.
  for (GltfCompression c : {GltfCompression::kMeshopt, GltfCompression::kQuantize, GltfCompression::kNone}) {
    static const Sequence s = make_sample_animation({16, 24, 40});
    basis::GltfBasisOptions o;
    o.compression = c;
    o.quality = 9;
    std::vector<uint8_t> glb, gltf;
    auto a = make_memory_source(s), b = make_memory_source(s);
    ASSERT_TRUE(basis::encode_gltf_basis(*a, true, o, &glb).ok());
    ASSERT_TRUE(basis::encode_gltf_basis(*b, false, o, &gltf).ok());
    auto x = open_gltf_bytes(glb, true, "t.glb");
    auto y = open_gltf_bytes(gltf, false, "t.gltf");
    ASSERT_TRUE(x.ok() && y.ok());
    auto fx = read_all(**x), fy = read_all(**y);
    ASSERT_TRUE(fx.ok() && fy.ok());
    EXPECT_EQ(fx->positions, fy->positions) << gltf_compression_name(c);
    EXPECT_EQ(fx->info.frame_rate, 25.0);
    const std::string text(gltf.begin(), gltf.end());
    EXPECT_EQ(text.find("KHR_mesh_quantization") != std::string::npos, c != GltfCompression::kNone);
    EXPECT_EQ(text.find("EXT_meshopt_compression") != std::string::npos, c == GltfCompression::kMeshopt);
  }
}

}  // namespace
}  // namespace meshseq::io
