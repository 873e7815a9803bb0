// The truncated PCA (pca.h) and the glTF basis coder (gltf_basis.h): exact
// factorizations, round trips through the glTF reader within the error
// asked, the rate control's tolerances (the .msq encoder's), frame ranges,
// degenerate sequences.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "meshseq/basis/basis_internal.h"
#include "meshseq/basis/gltf_basis.h"
#include "meshseq/basis/pca.h"
#include "meshseq/io/formats.h"
#include "meshseq/io/gltf_morph.h"
#include "meshseq/metrics/metrics.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"

namespace meshseq::basis {
namespace {

// rows x cols data of rank `rank` plus a mean per row, column-major.
std::vector<float> low_rank(size_t rows, size_t cols, size_t rank, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::vector<double> a(rows * rank), b(rank * cols), mean(rows);
  for (double& x : a) x = g(rng);
  for (double& x : b) x = g(rng);
  for (double& x : mean) x = 10 * g(rng);
  std::vector<float> out(rows * cols);
  for (size_t t = 0; t < cols; ++t) {
    for (size_t i = 0; i < rows; ++i) {
      double v = mean[i];
      for (size_t r = 0; r < rank; ++r) v += a[r * rows + i] * b[r * cols + t] * std::pow(0.5, double(r));
      out[t * rows + i] = static_cast<float>(v);
    }
  }
  return out;
}

void expect_factorization(const std::vector<float>& data, size_t rows, size_t cols, const TruncatedBasis& b,
                          double tolerance) {
  for (size_t j = 0; j < b.components(); ++j) {
    if (j > 0) {
      EXPECT_GE(b.singular[j - 1], b.singular[j]);
    }
    // Orthonormal where the Gram matrix resolves them (pca.h): the components
    // of float rounding below are not.
    if (b.singular[j] < 1e-3 * b.singular[0]) continue;
    for (size_t l = 0; l <= j; ++l) {
      double uu = 0, vv = 0;
      for (size_t i = 0; i < rows; ++i) uu += b.u_row(j)[i] * b.u_row(l)[i];
      for (size_t t = 0; t < cols; ++t) vv += b.v_row(j)[t] * b.v_row(l)[t];
      EXPECT_NEAR(uu, j == l ? 1.0 : 0.0, 1e-9) << j << " " << l;
      EXPECT_NEAR(vv, j == l ? 1.0 : 0.0, 1e-9) << j << " " << l;
    }
  }
  double worst = 0;
  for (size_t t = 0; t < cols; ++t) {
    for (size_t i = 0; i < rows; ++i) {
      double v = b.mean[i];
      for (size_t j = 0; j < b.components(); ++j) v += b.u_row(j)[i] * b.coefficient(j, t);
      worst = std::max(worst, std::fabs(v - data[t * rows + i]));
    }
  }
  EXPECT_LE(worst, tolerance);
}

TEST(Pca, RecoversALowRankBlockThroughTheGramMatrix) {
  const size_t rows = 300, cols = 40, rank = 6;
  const auto data = low_rank(rows, cols, rank, 1);
  const TruncatedBasis b = truncated_basis(data, rows, cols, 20);
  // Rank 6 about the mean: the rest is float rounding, far below the floor.
  EXPECT_LE(b.components(), 20u);
  EXPECT_GE(b.components(), rank);
  expect_factorization(data, rows, cols, b, 1e-4);
  double kept = 0;
  for (size_t j = 0; j < rank; ++j) kept += b.singular[j] * b.singular[j];
  EXPECT_NEAR(kept / b.energy, 1.0, 1e-9);
}

TEST(Pca, TheCovarianceRouteGivesTheSameComponents) {
  // rows < cols: the rows x rows covariance is the smaller product.
  const size_t rows = 24, cols = 90, rank = 5;
  const auto data = low_rank(rows, cols, rank, 2);
  const TruncatedBasis b = truncated_basis(data, rows, cols, rank);
  ASSERT_EQ(b.components(), rank);
  expect_factorization(data, rows, cols, b, 2e-4);
  // The same block transposed has the same singular values.
  std::vector<float> t(data.size());
  for (size_t c = 0; c < cols; ++c) {
    for (size_t r = 0; r < rows; ++r) t[r * cols + c] = data[c * rows + r];
  }
  const TruncatedBasis bt = truncated_basis(t, cols, rows, rank, false);
  const TruncatedBasis bn = truncated_basis(data, rows, cols, rank, false);
  for (size_t j = 0; j < rank; ++j) EXPECT_NEAR(bt.singular[j], bn.singular[j], 1e-9 * bn.singular[0]);
}

TEST(Pca, TruncatesAndKeepsTheEnergyLeftOut) {
  const size_t rows = 120, cols = 30;
  const auto data = low_rank(rows, cols, 10, 3);
  const TruncatedBasis b = truncated_basis(data, rows, cols, 3);
  ASSERT_EQ(b.components(), 3u);
  double kept = 0;
  for (double s : b.singular) kept += s * s;
  EXPECT_GT(b.energy - kept, 0.0);
  // Signs are deterministic: the largest entry of each u_j is positive.
  for (size_t j = 0; j < 3; ++j) {
    const double* u = b.u_row(j);
    size_t at = 0;
    for (size_t i = 1; i < rows; ++i) {
      if (std::fabs(u[i]) > std::fabs(u[at])) at = i;
    }
    EXPECT_GT(u[at], 0.0);
  }
}

TEST(Pca, AConstantBlockHasNoComponent) {
  std::vector<float> data(50 * 8, 3.5f);
  const TruncatedBasis b = truncated_basis(data, 50, 8, 8);
  EXPECT_EQ(b.components(), 0u);
  EXPECT_EQ(b.energy, 0.0);
  EXPECT_DOUBLE_EQ(b.mean[7], 3.5);
}

// ---------------------------------------------------------------------------
// The coder.

const Sequence& sample() {
  static const Sequence s = make_sample_animation({32, 48, 80});
  return s;
}

struct Encoded {
  GltfBasisResult result;
  std::vector<uint8_t> bytes;
  ErrorMetrics read_back;  // the file read by the glTF reader, against the input
  uint32_t frames_read = 0;
};

Encoded encode(const Sequence& s, const GltfBasisOptions& o, bool binary = true) {
  Encoded e;
  auto src = make_memory_source(s);
  auto r = encode_gltf_basis(*src, binary, o, &e.bytes);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return e;
  e.result = *r;
  auto back = io::open_gltf_bytes(e.bytes, binary, binary ? "t.glb" : "t.gltf");
  EXPECT_TRUE(back.ok()) << back.status().message();
  if (!back.ok()) return e;
  e.frames_read = (*back)->info().frame_count;
  auto ref = make_memory_source(s);
  auto m = compare_sequences(*ref, **back);
  EXPECT_TRUE(m.ok()) << m.status().message();
  if (m.ok()) e.read_back = *m;
  return e;
}

double bpvf(const Sequence& s, size_t bytes) {
  return 8.0 * double(bytes) / (double(s.info.vertex_count) * s.info.frame_count);
}

class Compression : public ::testing::TestWithParam<io::GltfCompression> {};

TEST_P(Compression, KgErrorOfTheFileReadBackLandsWithinFivePercentOfTheTarget) {
  const bool meshopt = GetParam() == io::GltfCompression::kMeshopt;
  for (double kg : meshopt ? std::vector<double>{0.1, 0.5, 2.0} : std::vector<double>{0.2, 2.0}) {
    GltfBasisOptions o;
    o.compression = GetParam();
    o.target_kg = kg;
    const Encoded e = encode(sample(), o);
    EXPECT_EQ(e.frames_read, sample().info.frame_count);
    // What the encoder reports is what the reader gives.
    EXPECT_DOUBLE_EQ(e.result.error.kg_error_percent, e.read_back.kg_error_percent);
    if (meshopt) {
      EXPECT_NEAR(e.read_back.kg_error_percent, kg, 0.05 * kg) << "target " << kg;
    } else {
      // The rate moves in steps (a target's bytes do not depend on its
      // step): never above the target.
      EXPECT_LE(e.read_back.kg_error_percent, kg * 1.03) << "target " << kg;
      EXPECT_GT(e.read_back.kg_error_percent, kg * 0.5) << "target " << kg;
    }
    EXPECT_EQ(e.result.bytes, e.bytes.size());
  }
}

TEST_P(Compression, FileSizeLandsWithinThreePercentOfTheTargetRate) {
  const bool stepped = GetParam() != io::GltfCompression::kMeshopt;
  const std::vector<double> rates = GetParam() == io::GltfCompression::kNone       ? std::vector<double>{12, 24}
                                    : GetParam() == io::GltfCompression::kQuantize ? std::vector<double>{6, 12}
                                                                                   : std::vector<double>{2, 4, 8};
  double previous_kg = INFINITY;
  for (double r : rates) {
    GltfBasisOptions o;
    o.compression = GetParam();
    o.target_bpvf = r;
    const Encoded e = encode(sample(), o);
    const double got = bpvf(sample(), e.bytes.size());
    EXPECT_DOUBLE_EQ(got, e.result.bpvf());
    EXPECT_LE(got, r * 1.01) << "target " << r;  // every byte counted, the target not exceeded
    if (!stepped) {
      EXPECT_NEAR(got, r, 0.03 * r) << "target " << r;
    }
    EXPECT_LT(e.read_back.kg_error_percent, previous_kg) << "more bits, less error";
    previous_kg = e.read_back.kg_error_percent;
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, Compression,
                         ::testing::Values(io::GltfCompression::kMeshopt, io::GltfCompression::kQuantize,
                                           io::GltfCompression::kNone),
                         [](const auto& p) { return std::string(io::gltf_compression_name(p.param)); });

TEST(GltfBasis, QualitySetsTheStep) {
  double previous = INFINITY;
  for (double q : {6.0, 9.0, 12.0}) {
    GltfBasisOptions o;
    o.quality = q;
    const Encoded e = encode(sample(), o);
    EXPECT_LT(e.read_back.kg_error_percent, previous);
    previous = e.read_back.kg_error_percent;
    // Delta is the first frame's bounding-box diagonal x 2^-q.
    const auto f = sample().frame(0);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < f.size(); ++i) {
      lo[i % 3] = std::min<double>(lo[i % 3], f[i]);
      hi[i % 3] = std::max<double>(hi[i % 3], f[i]);
    }
    const double diag = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                  (hi[2] - lo[2]) * (hi[2] - lo[2]));
    EXPECT_NEAR(e.result.step, diag * std::exp2(-q), 1e-12 * diag);
  }
}

TEST(GltfBasis, LongSequencesGetSeveralRangesShownOneAtATime) {
  GltfBasisOptions o;
  o.target_kg = 0.5;
  o.max_range_frames = 30;
  for (bool binary : {true, false}) {
    const Encoded e = encode(sample(), o, binary);
    ASSERT_EQ(e.result.ranges.size(), 3u);  // 80 frames, at most 30 each
    uint32_t next = 0;
    for (const RangeReport& r : e.result.ranges) {
      EXPECT_EQ(r.first_frame, next);
      EXPECT_GE(r.targets, 1u);
      EXPECT_GE(r.keys, 2u);
      next += r.frames;
    }
    EXPECT_EQ(next, 80u);
    EXPECT_EQ(e.frames_read, 80u);
    EXPECT_NEAR(e.read_back.kg_error_percent, 0.5, 0.05 * 0.5);
  }
}

TEST(GltfBasis, ARangeThatWantsMoreTargetsThanAllowedIsSplit) {
  GltfBasisOptions o;
  o.target_kg = 0.5;
  o.max_targets = 3;
  const Encoded e = encode(sample(), o);
  EXPECT_GT(e.result.ranges.size(), 1u);
  for (const RangeReport& r : e.result.ranges) EXPECT_LE(r.targets, 3u);
  EXPECT_EQ(e.frames_read, 80u);
}

TEST(GltfBasis, OneFrameIsTheBaseAlone) {
  Sequence s = testing::make_wave_sequence(6, 5, 1);
  GltfBasisOptions o;
  o.quality = 12;
  const Encoded e = encode(s, o);
  EXPECT_EQ(e.frames_read, 1u);
  ASSERT_EQ(e.result.ranges.size(), 1u);
  EXPECT_EQ(e.result.ranges[0].targets, 0u);
  // The base's grid is about the step.
  EXPECT_LE(e.read_back.max_abs_error, e.result.step);
}

TEST(GltfBasis, AStillSequenceKeepsItsFrames) {
  Sequence s = testing::make_wave_sequence(6, 5, 1);
  s.info.frame_count = 12;
  const std::vector<float> f0 = s.positions;
  for (int k = 1; k < 12; ++k) s.positions.insert(s.positions.end(), f0.begin(), f0.end());
  for (io::GltfCompression c : {io::GltfCompression::kMeshopt, io::GltfCompression::kNone}) {
    GltfBasisOptions o;
    o.compression = c;
    o.target_kg = 1.0;
    const Encoded e = encode(s, o);
    EXPECT_EQ(e.frames_read, 12u);
    ASSERT_EQ(e.result.ranges.size(), 1u);
    EXPECT_EQ(e.result.ranges[0].targets, 1u);  // a zero target carries the animation
    EXPECT_LE(e.read_back.kg_error_percent, 1.03);
  }
}

TEST(GltfBasis, NormalsAreStoredWhenAsked) {
  GltfBasisOptions o;
  o.target_kg = 0.5;
  const Encoded plain = encode(sample(), o);
  o.normals = true;
  const Encoded with = encode(sample(), o);
  EXPECT_GT(with.bytes.size(), plain.bytes.size());
  // Normals do not move the positions: the same error.
  EXPECT_NEAR(with.read_back.kg_error_percent, plain.read_back.kg_error_percent, 1e-9);
  const std::string text(with.bytes.begin(), with.bytes.end());
  EXPECT_NE(text.find("\"NORMAL\""), std::string::npos);
  EXPECT_EQ(std::string(plain.bytes.begin(), plain.bytes.end()).find("\"NORMAL\""), std::string::npos);
}

TEST(GltfBasis, VertexNormalsOfAFlatGridPointUp) {
  Sequence s = testing::make_wave_sequence(4, 4, 1);
  for (size_t i = 2; i < s.positions.size(); i += 3) s.positions[i] = 0.0f;
  std::vector<float> n(s.positions.size());
  internal::vertex_normals(s.positions, s.connectivity, n);
  for (size_t i = 0; i < n.size(); i += 3) {
    EXPECT_NEAR(n[i + 2], 1.0f, 1e-6);
    EXPECT_NEAR(n[i], 0.0f, 1e-6);
  }
}

TEST(GltfBasis, RefusesImpossibleRequests) {
  GltfBasisOptions o;
  o.target_kg = 0.5;
  o.target_bpvf = 2;
  EXPECT_EQ(validate_options(o).code(), StatusCode::kInvalidArgument);
  o = {};
  o.max_targets = 0;
  EXPECT_EQ(validate_options(o).code(), StatusCode::kInvalidArgument);
  Sequence s = testing::make_wave_sequence(4, 4, 3);
  s.connectivity.triangles.clear();
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  auto r = encode_gltf_basis(*src, true, {}, &bytes);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("needs faces"), std::string::npos);
}

TEST(GltfBasis, TheFileKeepsTheInputsVertexOrderAndFaces) {
  GltfBasisOptions o;
  o.target_kg = 0.2;
  const Encoded e = encode(sample(), o);
  auto back = io::open_gltf_bytes(e.bytes, true, "t.glb");
  ASSERT_TRUE(back.ok());
  ASSERT_NE((*back)->connectivity(), nullptr);
  // The same faces in the same order (each possibly rotated by the
  // triangle codec, orientation kept).
  const auto& in = sample().connectivity.triangles;
  const auto& out = (*back)->connectivity()->triangles;
  ASSERT_EQ(in.size(), out.size());
  for (size_t f = 0; f < in.size(); ++f) {
    const Triangle& a = in[f];
    const Triangle& b = out[f];
    const bool rotated = (b == a) || (b == Triangle{a[1], a[2], a[0]}) || (b == Triangle{a[2], a[0], a[1]});
    ASSERT_TRUE(rotated) << "face " << f;
  }
}

TEST(GltfBasis, RealChickenAtKg02) {
  MESHSEQ_REQUIRE_DATA(pc2, "chicken/chicken.pc2");
  io::SourceOptions so;
  so.mesh_path = testing::data_file("chicken/chicken.obj");
  auto src = io::open_source(pc2, so);
  ASSERT_TRUE(src.ok()) << src.status().message();
  // Its first 200 frames (the suite's time; the whole sequence is the RD
  // benchmark's).
  auto all = read_all(**src);
  ASSERT_TRUE(all.ok());
  Sequence s = std::move(all).value();
  s.info.frame_count = 200;
  s.positions.resize(s.info.floats_per_frame() * 200);
  GltfBasisOptions o;
  o.target_kg = 0.2;
  const Encoded e = encode(s, o);
  EXPECT_NEAR(e.read_back.kg_error_percent, 0.2, 0.03 * 0.2);
  // BENCHMARKS.md: gltfpack needs 24.5 bpvf on the 400 frames; this coder
  // under a third on half of them.
  EXPECT_LT(e.result.bpvf(), 24.47 / 3);
}

}  // namespace
}  // namespace meshseq::basis
