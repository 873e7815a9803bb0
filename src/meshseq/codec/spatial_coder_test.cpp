// The default profile's spatial prediction round-trips exactly: the
// decoder's values and predictors equal the encoder's, every value sits on
// the grid around predict_value() (so the encoder's residuals are the
// decoder's), and the quantization error stays within the dead-zone bound;
// on meshes with boundaries, several components and isolated vertices, in
// breadth-first and in arbitrary coding orders.
#include "meshseq/codec/spatial_coder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/spatial_quantizer.h"

namespace meshseq::codec {
namespace {

// A w x h grid patch of 2 (w - 1)(h - 1) triangles starting at vertex `first`.
void add_grid(Connectivity& c, uint32_t first, uint32_t w, uint32_t h) {
  for (uint32_t y = 0; y + 1 < h; ++y) {
    for (uint32_t x = 0; x + 1 < w; ++x) {
      const uint32_t a = first + y * w + x, b = a + 1, d = a + w, e = d + 1;
      c.triangles.push_back({a, b, e});
      c.triangles.push_back({a, e, d});
    }
  }
}

struct Mesh {
  std::string name;
  Connectivity c;
};

std::vector<Mesh> test_meshes() {
  std::vector<Mesh> meshes;
  {
    Mesh m{"grid with a boundary", {}};
    m.c.vertex_count = 7 * 5;
    add_grid(m.c, 0, 7, 5);
    meshes.push_back(m);
  }
  {
    // Two grids, a lone tetrahedron, and isolated vertices between them
    // and at the end (in no triangle).
    Mesh m{"components and isolated vertices", {}};
    add_grid(m.c, 0, 4, 4);   // vertices 0..15
    add_grid(m.c, 18, 5, 3);  // 16, 17 isolated; 18..32
    const uint32_t t = 33;    // tetrahedron 33..36
    m.c.triangles.push_back({t, t + 1, t + 2});
    m.c.triangles.push_back({t, t + 3, t + 1});
    m.c.triangles.push_back({t + 1, t + 3, t + 2});
    m.c.triangles.push_back({t, t + 2, t + 3});
    m.c.vertex_count = 40;  // 37..39 isolated
    meshes.push_back(m);
  }
  {
    // Three triangles on one edge (non-manifold) plus a fan.
    Mesh m{"non-manifold edge", {}};
    m.c.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {2, 1, 5}, {2, 5, 6}, {2, 6, 7}};
    m.c.vertex_count = 8;
    meshes.push_back(m);
  }
  return meshes;
}

// Frames of smooth motion with noise, values around `scale`.
std::vector<std::vector<float>> make_frames(uint32_t vertices, uint32_t count, float scale, std::mt19937& rng) {
  std::normal_distribution<float> noise(0.0f, 0.05f * scale);
  std::vector<std::vector<float>> frames(count, std::vector<float>(3 * size_t{vertices}));
  for (uint32_t k = 0; k < count; ++k) {
    for (uint32_t v = 0; v < vertices; ++v) {
      for (int a = 0; a < 3; ++a) {
        frames[k][3 * v + a] = scale * std::sin(0.3f * static_cast<float>(v) + 0.7f * static_cast<float>(a) +
                                                0.2f * static_cast<float>(k)) +
                               noise(rng);
      }
    }
  }
  return frames;
}

struct Stream {
  std::vector<std::vector<int32_t>> values;
  std::vector<Predictors> predictors;
  std::vector<SpatialFrame> frames;
};

// A stream over `inputs`, each frame referring to the one before (as the
// codec's LF chain and HF levels do), the first to `first_ref` if given.
Stream make_stream(const std::vector<std::vector<float>>& inputs, std::array<float, 3> step,
                   const std::vector<int32_t>* first_ref) {
  Stream s;
  s.values.assign(inputs.size(), std::vector<int32_t>(inputs[0].size(), 0));
  s.predictors.assign(inputs.size(), Predictors{});
  for (size_t k = 0; k < inputs.size(); ++k) {
    SpatialFrame f;
    f.values = s.values[k].data();
    f.ref = k > 0 ? s.values[k - 1].data() : (first_ref ? first_ref->data() : nullptr);
    f.predictors = &s.predictors[k];
    f.input = inputs[k].data();
    f.step = step;
    s.frames.push_back(f);
  }
  return s;
}

std::vector<int32_t> to_positions(const std::vector<int32_t>& vertex_layout, const CodingGraph& g) {
  std::vector<int32_t> out(vertex_layout.size());
  for (size_t j = 0; j < g.order.size(); ++j) {
    for (int a = 0; a < 3; ++a) out[3 * j + a] = vertex_layout[3 * size_t{g.order[j]} + a];
  }
  return out;
}

void check_round_trip(const std::string& what, const CodingGraph& g, bool lf,
                      const std::vector<std::vector<float>>& inputs, std::array<float, 3> step,
                      const std::vector<int32_t>* first_ref) {
  SCOPED_TRACE(what);
  Stream enc = make_stream(inputs, step, first_ref);
  spatial_quantize(enc.frames, g, lf);
  const std::vector<uint8_t> bytes = encode_spatial(enc.frames, g, lf);

  Stream dec = make_stream(inputs, step, first_ref);
  for (auto& f : dec.frames) f.input = nullptr;
  ASSERT_TRUE(decode_spatial(bytes, dec.frames, g, lf));
  for (size_t k = 0; k < inputs.size(); ++k) {
    ASSERT_EQ(dec.values[k], enc.values[k]) << "frame " << k;
    ASSERT_EQ(dec.predictors[k], enc.predictors[k]) << "frame " << k;
  }

  // Every value lies on the grid of whole steps around its prediction
  // (the residual the encoder coded is an integer), and within the
  // dead-zone quantizer's error of the input.
  const uint32_t n = static_cast<uint32_t>(g.order.size());
  for (size_t k = 0; k < inputs.size(); ++k) {
    const std::vector<int32_t> cur = to_positions(dec.values[k], g);
    std::vector<int32_t> ref;
    if (dec.frames[k].ref)
      ref = to_positions(std::vector<int32_t>(dec.frames[k].ref, dec.frames[k].ref + 3 * size_t{n}), g);
    for (uint32_t j = 0; j < n; ++j) {
      for (int a = 0; a < 3; ++a) {
        const Predictor p = static_cast<Predictor>(dec.predictors[k][a]);
        const int64_t pred = predict_value(p, cur.data(), ref.empty() ? nullptr : ref.data(), g, j, a, lf);
        const int64_t v = cur[3 * size_t{j} + a];
        ASSERT_EQ((v - pred) % kFractionOne, 0) << "frame " << k << " position " << j << " axis " << a;
        const double decoded = static_cast<double>(v) / kFractionOne * step[a];
        const double input = inputs[k][3 * size_t{g.order[j]} + a];
        ASSERT_LE(std::abs(decoded - input), (0.5 + 0.13) * step[a] + 1e-9 * std::abs(input))
            << "frame " << k << " position " << j << " axis " << a;
      }
    }
  }
}

// Edge (a, b) shared by three triangles: v's parallelogram could use w1 or
// w2, both coded before it. The graph takes the one of lower input index
// (w1) whatever the coding order (coding_graph.cpp: deterministic on both
// sides).
TEST(CodingGraph, ParallelogramTiesGoToTheLowestInputIndex) {
  enum : uint32_t { a = 0, b = 1, w1 = 2, w2 = 3, v = 4 };
  Connectivity c;
  c.vertex_count = 5;
  c.triangles = {{a, b, w1}, {b, a, w2}, {v, a, b}};
  // Positions: a 0, b 1, w2 2, w1 3, v 4.
  EXPECT_EQ(make_graph_in_order(c, std::vector<uint32_t>{a, b, w2, w1, v}).parallelogram[4],
            (std::array<int32_t, 3>{0, 1, 3}));
  // Positions: a 0, b 1, w1 2, w2 3, v 4.
  EXPECT_EQ(make_graph_in_order(c, std::vector<uint32_t>{a, b, w1, w2, v}).parallelogram[4],
            (std::array<int32_t, 3>{0, 1, 2}));
}

// The mesh's breadth-first coding graph, and one in an order shuffled with `rng`.
std::vector<CodingGraph> breadth_first_and_shuffled(const Connectivity& c, std::mt19937& rng) {
  std::vector<CodingGraph> graphs;
  graphs.push_back(make_breadth_first_graph(c));
  std::vector<uint32_t> shuffled(c.vertex_count);
  std::iota(shuffled.begin(), shuffled.end(), 0u);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  graphs.push_back(make_graph_in_order(c, shuffled));
  return graphs;
}

TEST(SpatialCoder, RoundTripsExactlyOnBoundariesComponentsAndIsolatedVertices) {
  std::mt19937 rng(7);
  for (const Mesh& m : test_meshes()) {
    const std::vector<CodingGraph> graphs = breadth_first_and_shuffled(m.c, rng);
    for (size_t gi = 0; gi < graphs.size(); ++gi) {
      const CodingGraph& g = graphs[gi];
      const std::string where = m.name + (gi == 0 ? ", breadth-first" : ", shuffled order");
      // LF: positions (large values, temporal predictors available after
      // the first frame, and from the first with a reference).
      const auto lf = make_frames(m.c.vertex_count, 5, 3.0f, rng);
      check_round_trip(where + ", LF", g, true, lf, {0.01f, 0.02f, 0.005f}, nullptr);
      std::vector<int32_t> reference(3 * size_t{m.c.vertex_count});
      for (size_t i = 0; i < reference.size(); ++i)
        reference[i] = static_cast<int32_t>(lf[0][i] / 0.01f) * kFractionOne;
      check_round_trip(where + ", LF with a reference", g, true, lf, {0.01f, 0.01f, 0.01f}, &reference);
      // HF: small detail coefficients, most of them zero at a coarse step.
      const auto hf = make_frames(m.c.vertex_count, 6, 0.05f, rng);
      check_round_trip(where + ", HF fine", g, false, hf, {0.001f, 0.001f, 0.002f}, nullptr);
      check_round_trip(where + ", HF coarse", g, false, hf, {0.04f, 0.04f, 0.04f}, nullptr);
    }
  }
}

// The KLT encoder's component coded alone (first axis only) quantizes and
// codes exactly as the general quantizer and coder do on that frame: the
// same predictors, values and bytes, on every test mesh and order, at fine
// and coarse steps, with values beyond the grid's range too.
TEST(SpatialCoder, FirstAxisAloneEqualsTheGeneralPath) {
  std::mt19937 rng(11);
  std::normal_distribution<float> normal;
  for (const Mesh& m : test_meshes()) {
    const std::vector<CodingGraph> graphs = breadth_first_and_shuffled(m.c, rng);
    for (size_t gi = 0; gi < graphs.size(); ++gi) {
      const CodingGraph& g = graphs[gi];
      const uint32_t n = m.c.vertex_count;
      for (float scale : {0.0f, 0.01f, 1.0f, 30.0f, 1e9f}) {
        for (float step : {0.003f, 0.05f, 1.0f}) {
          const std::string where = m.name + (gi == 0 ? ", breadth-first" : ", shuffled") + ", scale " +
                                    std::to_string(scale) + ", step " + std::to_string(step);
          std::vector<float> x(n), input(3 * size_t{n}, 0.0f);
          for (uint32_t v = 0; v < n; ++v) {
            // A smooth field plus noise: the predictors differ in cost.
            x[v] = scale * (0.3f * static_cast<float>(v % 7) + normal(rng));
            input[3 * size_t{v}] = x[v];
          }
          std::vector<int32_t> values(3 * size_t{n}, 0);
          Predictors predictors{};
          SpatialFrame f;
          f.values = values.data();
          f.predictors = &predictors;
          f.input = input.data();
          f.step = {step, 1.0f, 1.0f};
          spatial_quantize(std::span<const SpatialFrame>(&f, 1), g, true);
          const std::vector<uint8_t> bytes = encode_spatial(std::span<const SpatialFrame>(&f, 1), g, true);

          std::vector<int32_t> cur(3 * size_t{n}, -1);
          const Predictor p = spatial_quantize_first_axis(x, step, g, cur.data());
          EXPECT_EQ(static_cast<uint8_t>(p), predictors[0]) << where;
          EXPECT_EQ(predictors[1], static_cast<uint8_t>(Predictor::kPrevious)) << where;
          EXPECT_EQ(predictors[2], static_cast<uint8_t>(Predictor::kPrevious)) << where;
          for (uint32_t v = 0; v < n; ++v) {
            const size_t j = 3 * size_t{g.position[v]};
            ASSERT_EQ(cur[j], values[3 * size_t{v}]) << where << ", vertex " << v;
            ASSERT_EQ(cur[j + 1], 0) << where;
            ASSERT_EQ(cur[j + 2], 0) << where;
          }
          EXPECT_EQ(encode_first_axis(cur.data(), p, g), bytes) << where;
        }
      }
    }
  }
}

TEST(SpatialCoder, CorruptStreamsFailOrStayInRange) {
  std::mt19937 rng(11);
  const Mesh m = test_meshes()[1];
  const CodingGraph g = make_breadth_first_graph(m.c);
  const auto inputs = make_frames(m.c.vertex_count, 4, 2.0f, rng);
  Stream enc = make_stream(inputs, {0.01f, 0.01f, 0.01f}, nullptr);
  spatial_quantize(enc.frames, g, true);
  std::vector<uint8_t> bytes = encode_spatial(enc.frames, g, true);
  ASSERT_GT(bytes.size(), 8u);
  size_t failures = 0;
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::vector<uint8_t> damaged = bytes;
    damaged[i] ^= 0x5a;
    Stream dec = make_stream(inputs, {0.01f, 0.01f, 0.01f}, nullptr);
    if (!decode_spatial(damaged, dec.frames, g, true)) {
      ++failures;
      continue;
    }
    for (const auto& frame : dec.values) {
      for (int32_t v : frame) ASSERT_LE(std::abs(int64_t{v}), kMaxSpatialValue);
    }
  }
  // A flipped byte is detected most of the time (the stream must be used up
  // exactly); where it is not, the values stay in range.
  EXPECT_GT(failures, bytes.size() / 2);
  Stream truncated = make_stream(inputs, {0.01f, 0.01f, 0.01f}, nullptr);
  EXPECT_FALSE(decode_spatial(std::span<const uint8_t>(bytes).first(bytes.size() / 2), truncated.frames, g, true));
}

}  // namespace
}  // namespace meshseq::codec
