// glTF: the exact morph-target scheme, round trips, the structure viewers
// need, files written by other tools (LINEAR, sparse, external .bin,
// CUBICSPLINE), and malformed files.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "meshseq/core/byte_io.h"
#include "meshseq/io/formats.h"
#include "meshseq/io/gltf_exact.h"
#include "meshseq/testing/testing.h"

namespace meshseq::io {
namespace {

using nlohmann::json;
using testing::TempDir;

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float from_bits(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

bool same_bits(std::span<const float> a, std::span<const float> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size_bytes()) == 0;
}

// Frames a naive base + delta cannot reproduce: coordinates that pass near 0,
// swing across many binades, hold -0.0 or subnormals, or are random bits.
std::vector<float> hostile_frames(size_t n, size_t frames, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<float> f(n * frames);
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = 0; k < frames; ++k) {
      float& o = f[k * n + i];
      switch (i % 6) {
        case 0:
          o = 0.5f - 0.999f * static_cast<float>(k) / static_cast<float>(frames);
          break;
        case 1:
          o = k % 2 ? 1e30f : 1e-30f;
          break;
        case 2:
          o = k == frames / 2 ? -0.0f : 0.25f;
          break;
        case 3:
          o = from_bits(1 + static_cast<uint32_t>(k));
          break;  // subnormals
        case 4: {
          uint32_t u;
          do u = rng();
          while (!std::isfinite(from_bits(u)));
          o = from_bits(u);
          break;
        }
        default:
          o = 3.0f + 0.001f * static_cast<float>(k);
          break;  // near frame 0
      }
    }
  }
  return f;
}

TEST(GltfExact, EveryFrameComesBackBitForBit) {
  const size_t n = 600, frames = 40;
  const std::vector<float> original = hostile_frames(n, frames, 3);
  std::vector<float> deltas = original, base;
  make_exact_morph_targets(deltas, n, &base);
  for (size_t k = 0; k < frames; ++k) {
    for (size_t i = 0; i < n; ++i) {
      const float back = base[i] + deltas[k * n + i];  // what a reader computes
      ASSERT_EQ(bits(back), bits(original[k * n + i])) << "frame " << k << " coordinate " << i;
    }
  }
  // The naive scheme (base = frame 0, delta = o - base) fails on these.
  size_t naive_failures = 0;
  for (size_t k = 0; k < frames; ++k) {
    for (size_t i = 0; i < n; ++i) {
      const float d = original[k * n + i] - original[i];
      naive_failures += bits(original[i] + d) != bits(original[k * n + i]);
    }
  }
  EXPECT_GT(naive_failures, 100u);
}

TEST(GltfExact, TheBaseIsFrameZeroWhenTheMotionAllowsIt) {
  // Every coordinate stays within a factor of 2 of its frame-0 value.
  Sequence s = testing::make_wave_sequence(9, 9, 12);
  for (float& v : s.positions) v += 10.0f;
  std::vector<float> deltas = s.positions, base;
  EXPECT_EQ(make_exact_morph_targets(deltas, s.info.floats_per_frame(), &base), 0u);
  const auto f0 = s.frame(0);
  EXPECT_TRUE(same_bits(base, f0));
  // ... and the deltas of frame 0 are zeros.
  for (size_t i = 0; i < f0.size(); ++i) ASSERT_EQ(deltas[i], 0.0f);
}

TEST(GltfExact, NegativeZeroFallsBackToANegativeZeroBase) {
  std::vector<float> frames{1.0f, -0.0f, 1.0f}, base;  // one coordinate, 3 frames
  EXPECT_EQ(make_exact_morph_targets(frames, 1, &base), 1u);
  EXPECT_EQ(bits(base[0]), bits(-0.0f));
  EXPECT_EQ(bits(base[0] + frames[1]), bits(-0.0f));
  EXPECT_EQ(base[0] + frames[0], 1.0f);
}

Sequence hostile_sequence() {
  Sequence s = testing::make_wave_sequence(10, 10, 15);
  const std::vector<float> h = hostile_frames(s.info.floats_per_frame(), 15, 9);
  // Keep the wave in most vertices, hostile values in every fifth float.
  for (size_t i = 0; i < s.positions.size(); i += 5) s.positions[i] = h[i];
  return s;
}

Status write_sequence(const Sequence& s, const std::string& path) {
  auto source = make_memory_source(s);
  MESHSEQ_ASSIGN_OR_RETURN(auto sink, open_sink(path, s.info, &s.connectivity));
  return copy_frames(*source, *sink);
}

TEST(Gltf, GlbAndGltfRoundTripBitExact) {
  TempDir dir;
  const Sequence s = hostile_sequence();
  for (const char* name : {"a.glb", "a.gltf"}) {
    const std::string path = dir.file(name);
    Status w = write_sequence(s, path);
    ASSERT_TRUE(w.ok()) << w.message();
    auto source = open_source(path);
    ASSERT_TRUE(source.ok()) << source.status().message();
    EXPECT_EQ((*source)->info().frame_rate, 25.0);
    auto back = read_all(**source);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->connectivity, s.connectivity) << name;
    EXPECT_TRUE(same_bits(back->positions, s.positions)) << name;
  }
}

TEST(Gltf, WritesWhatViewersExpect) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(4, 4, 5);
  s.info.frame_rate = 30;
  ASSERT_TRUE(write_sequence(s, dir.file("v.glb")).ok());
  tinygltf::Model m;
  std::string err, warn;
  tinygltf::TinyGLTF loader;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, dir.file("v.glb"))) << err;
  EXPECT_EQ(m.asset.version, "2.0");
  ASSERT_EQ(m.meshes.size(), 1u);
  ASSERT_EQ(m.meshes[0].primitives.size(), 1u);
  const tinygltf::Primitive& p = m.meshes[0].primitives[0];
  EXPECT_EQ(p.mode, TINYGLTF_MODE_TRIANGLES);
  ASSERT_EQ(p.targets.size(), 5u);  // one morph target per frame, frame 0 included
  // POSITION accessors (base and targets) carry min and max, as the spec requires.
  EXPECT_EQ(m.accessors[size_t(p.attributes.at("POSITION"))].minValues.size(), 3u);
  for (const auto& t : p.targets) {
    const tinygltf::Accessor& a = m.accessors[size_t(t.at("POSITION"))];
    EXPECT_EQ(a.maxValues.size(), 3u);
    EXPECT_EQ(a.count, 16u);
  }
  // Shown without the animation: target 0 (frame 0) at weight 1.
  EXPECT_EQ(m.meshes[0].weights, (std::vector<double>{1, 0, 0, 0, 0}));
  EXPECT_EQ(m.meshes[0].extras.Get("targetNames").Get(4).Get<std::string>(), "frame_0004");
  ASSERT_EQ(m.animations.size(), 1u);
  const tinygltf::AnimationSampler& sampler = m.animations[0].samplers[0];
  EXPECT_EQ(sampler.interpolation, "STEP");
  EXPECT_EQ(m.animations[0].channels[0].target_path, "weights");
  EXPECT_EQ(m.animations[0].channels[0].target_node, 0);
  const tinygltf::Accessor& times = m.accessors[size_t(sampler.input)];
  const tinygltf::Accessor& weights = m.accessors[size_t(sampler.output)];
  EXPECT_EQ(times.count, 5u);
  EXPECT_EQ(times.maxValues, (std::vector<double>{static_cast<float>(4.0 / 30)}));
  EXPECT_EQ(weights.count, 25u);
  const auto& view = m.bufferViews[size_t(weights.bufferView)];
  const float* w = reinterpret_cast<const float*>(m.buffers[0].data.data() + view.byteOffset);
  for (size_t k = 0; k < 5; ++k) {
    for (size_t j = 0; j < 5; ++j) ASSERT_EQ(w[k * 5 + j], k == j ? 1.0f : 0.0f);
  }
}

// A file as another tool might write it: .gltf + external .bin, LINEAR
// weights, a sparse morph target without a buffer view, uint16 indices.
struct HandMade {
  json gltf;
  std::vector<uint8_t> bin;

  size_t add(const void* data, size_t n) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t at = bin.size();
    const auto* p = static_cast<const uint8_t*>(data);
    bin.insert(bin.end(), p, p + n);
    gltf["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at}, {"byteLength", n}});
    return gltf["bufferViews"].size() - 1;
  }
  void write(const std::string& dir, const std::string& name) {
    gltf["buffers"] = json::array({{{"uri", name + ".bin"}, {"byteLength", bin.size()}}});
    std::ofstream(dir + "/" + name + ".gltf") << gltf.dump(1);
    testing::write_bytes(dir + "/" + name + ".bin", bin);
  }
};

HandMade hand_made(const std::string& interpolation, const std::vector<float>& weights, size_t keys) {
  HandMade h;
  h.gltf = {{"asset", {{"version", "2.0"}, {"generator", "hand"}}}, {"bufferViews", json::array()}};
  const float base[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint16_t indices[] = {0, 1, 2};
  const float delta0[] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  const uint8_t sparse_index[] = {2};
  const float sparse_value[] = {0, 0, 5};
  std::vector<float> times;
  for (size_t k = 0; k < keys; ++k) times.push_back(static_cast<float>(k) * 0.5f);
  const size_t vb = h.add(base, sizeof base), vi = h.add(indices, sizeof indices), vd = h.add(delta0, sizeof delta0),
               vsi = h.add(sparse_index, 1), vsv = h.add(sparse_value, sizeof sparse_value),
               vt = h.add(times.data(), times.size() * 4), vw = h.add(weights.data(), weights.size() * 4);
  h.gltf["accessors"] = json::array({
      {{"bufferView", vb},
       {"componentType", 5126},
       {"count", 3},
       {"type", "VEC3"},
       {"min", {0, 0, 0}},
       {"max", {1, 1, 0}}},
      {{"bufferView", vi}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}},
      {{"bufferView", vd},
       {"componentType", 5126},
       {"count", 3},
       {"type", "VEC3"},
       {"min", {1, 1, 1}},
       {"max", {1, 1, 1}}},
      {{"componentType", 5126},
       {"count", 3},
       {"type", "VEC3"},
       {"min", {0, 0, 0}},
       {"max", {0, 0, 5}},
       {"sparse",
        {{"count", 1},
         {"indices", {{"bufferView", vsi}, {"componentType", 5121}}},
         {"values", {{"bufferView", vsv}}}}}},
      {{"bufferView", vt},
       {"componentType", 5126},
       {"count", keys},
       {"type", "SCALAR"},
       {"min", {times.front()}},
       {"max", {times.back()}}},
      {{"bufferView", vw}, {"componentType", 5126}, {"count", weights.size()}, {"type", "SCALAR"}},
  });
  h.gltf["meshes"] = json::array(
      {{{"primitives", json::array({{{"attributes", {{"POSITION", 0}}},
                                     {"indices", 1},
                                     {"targets", json::array({{{"POSITION", 2}}, {{"POSITION", 3}}})}}})}}});
  h.gltf["nodes"] = json::array({{{"mesh", 0}}});
  h.gltf["scenes"] = json::array({{{"nodes", {0}}}});
  h.gltf["scene"] = 0;
  h.gltf["animations"] =
      json::array({{{"samplers", json::array({{{"input", 4}, {"output", 5}, {"interpolation", interpolation}}})},
                    {"channels", json::array({{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}})}}});
  return h;
}

std::vector<std::vector<float>> all_frames(FrameSource& s) {
  std::vector<std::vector<float>> frames;
  for (uint32_t k = 0; k < s.info().frame_count; ++k) {
    std::vector<float> f(s.info().floats_per_frame());
    Status st = s.read_frame(k, f);
    EXPECT_TRUE(st.ok()) << st.message();
    frames.push_back(f);
  }
  return frames;
}

TEST(Gltf, ReadsOtherToolsLinearWeightsSparseTargetsAndExternalBuffers) {
  TempDir dir;
  // Keys: base alone, target 0, target 1, half of each.
  hand_made("LINEAR", {0, 0, 1, 0, 0, 1, 0.5f, 0.5f}, 4).write(dir.path().string(), "hand");
  auto opened = open_source_described(dir.file("hand.gltf"));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  FrameSource& s = *opened->source;
  EXPECT_EQ(opened->format, Format::kGltf);
  EXPECT_EQ(s.info().frame_count, 4u);
  EXPECT_EQ(s.info().frame_rate, 2.0);  // keys every 0.5 s
  EXPECT_EQ(opened->input_bytes,
            testing::read_bytes(dir.file("hand.gltf")).size() + testing::read_bytes(dir.file("hand.bin")).size());
  ASSERT_NE(s.connectivity(), nullptr);
  EXPECT_EQ(s.connectivity()->triangles, (std::vector<Triangle>{{0, 1, 2}}));
  const auto f = all_frames(s);
  EXPECT_EQ(f[0], (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}));
  EXPECT_EQ(f[1], (std::vector<float>{1, 1, 1, 2, 1, 1, 1, 2, 1}));
  EXPECT_EQ(f[2], (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 5}));
  EXPECT_EQ(f[3], (std::vector<float>{0.5f, 0.5f, 0.5f, 1.5f, 0.5f, 0.5f, 0.5f, 1.5f, 3.0f}));
}

TEST(Gltf, CubicSplineWeightsAreReadAtTheirKeyValues) {
  TempDir dir;
  // Per key: in-tangents (2), values (2), out-tangents (2).
  hand_made("CUBICSPLINE", {9, 9, 1, 0, 9, 9, /**/ 9, 9, 0, 1, 9, 9}, 2).write(dir.path().string(), "cubic");
  auto s = open_source(dir.file("cubic.gltf"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  const auto f = all_frames(**s);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0], (std::vector<float>{1, 1, 1, 2, 1, 1, 1, 2, 1}));
  EXPECT_EQ(f[1], (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 5}));
}

TEST(Gltf, AStillMeshIsOneFrame) {
  TempDir dir;
  HandMade h = hand_made("LINEAR", {0, 0}, 1);
  h.gltf.erase("animations");
  h.gltf["meshes"][0]["weights"] = {0, 1};
  h.write(dir.path().string(), "still");
  auto s = open_source(dir.file("still.gltf"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  const auto f = all_frames(**s);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0], (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 5}));
}

void expect_refused(const std::string& path, StatusCode code, const std::string& message) {
  auto s = open_source(path);
  ASSERT_FALSE(s.ok()) << path;
  EXPECT_EQ(s.status().code(), code) << s.status().message();
  EXPECT_NE(s.status().message().find(message), std::string::npos) << s.status().message();
  EXPECT_EQ(s.status().message().rfind(path, 0), 0u) << s.status().message();
}

TEST(Gltf, RefusesMalformedGlbContainers) {
  TempDir dir;
  Sequence s = testing::make_wave_sequence(3, 3, 2);
  ASSERT_TRUE(write_sequence(s, dir.file("ok.glb")).ok());
  const std::vector<uint8_t> good = testing::read_bytes(dir.file("ok.glb"));
  auto variant = [&](const std::string& name, auto&& edit) {
    std::vector<uint8_t> b = good;
    edit(b);
    testing::write_bytes(dir.file(name), b);
    return dir.file(name);
  };
  expect_refused(variant("magic.glb", [](auto& b) { b[0] = 'x'; }), StatusCode::kCorrupt, "not a GLB file");
  expect_refused(variant("version.glb", [](auto& b) { b[4] = 1; }), StatusCode::kUnsupported, "GLB version 1");
  expect_refused(variant("cut.glb", [](auto& b) { b.resize(b.size() - 9); }), StatusCode::kTruncated, "the file has");
  expect_refused(variant("tiny.glb", [](auto& b) { b.resize(7); }), StatusCode::kTruncated,
                 "a GLB header needs 12 bytes");
  expect_refused(variant("extra.glb", [](auto& b) { b.push_back(0); }), StatusCode::kCorrupt,
                 "1 bytes after the end of the GLB data");
  expect_refused(variant("chunk.glb", [](auto& b) { b[16] = 'X'; }), StatusCode::kCorrupt,
                 "the chunk at offset 12 is not JSON");
  expect_refused(variant("json.glb", [](auto& b) { b[20] = '!'; }), StatusCode::kCorrupt, "invalid glTF");
  expect_refused(dir.file("missing.glb"), StatusCode::kIoError, "cannot open");
}

TEST(Gltf, RefusesInconsistentModels) {
  TempDir dir;
  const std::vector<float> w{0, 0, 1, 0};
  struct Case {
    const char* name;
    std::function<void(HandMade&)> edit;
    StatusCode code;
    const char* message;
  };
  const Case cases[] = {
      {"mode", [](HandMade& h) { h.gltf["meshes"][0]["primitives"][0]["mode"] = 0; }, StatusCode::kUnsupported,
       "has mode 0 (only TRIANGLES"},
      {"noposition", [](HandMade& h) { h.gltf["meshes"][0]["primitives"][0]["attributes"].erase("POSITION"); },
       StatusCode::kCorrupt, "has no POSITION"},
      {"index", [](HandMade& h) { h.bin[h.gltf["bufferViews"][1]["byteOffset"].get<size_t>()] = 7; },
       StatusCode::kCorrupt, "index 0 (triangle 1) is 7, beyond the 3 vertices"},
      {"overrun", [](HandMade& h) { h.gltf["accessors"][0]["count"] = 1000; }, StatusCode::kCorrupt,
       "needs 12000 bytes at offset 0 of buffer view 0"},
      {"weights", [](HandMade& h) { h.gltf["accessors"][5]["count"] = 3; }, StatusCode::kCorrupt,
       "the weights accessor has 3 values, 2 keys x 2 morph targets need 4"},
      {"extension", [](HandMade& h) { h.gltf["extensionsRequired"] = {"KHR_draco_mesh_compression"}; },
       StatusCode::kUnsupported, "KHR_draco_mesh_compression"},
      {"targetcount", [](HandMade& h) { h.gltf["accessors"][2]["count"] = 2; }, StatusCode::kCorrupt,
       "morph target 0 has 2 positions for 3 vertices"},
  };
  for (const Case& c : cases) {
    HandMade h = hand_made("LINEAR", w, 2);
    c.edit(h);
    h.write(dir.path().string(), c.name);
    expect_refused(dir.file(std::string(c.name) + ".gltf"), c.code, c.message);
  }
  std::ofstream(dir.file("text.gltf")) << "{ not json";
  expect_refused(dir.file("text.gltf"), StatusCode::kCorrupt, "invalid glTF");
}

}  // namespace
}  // namespace meshseq::io
