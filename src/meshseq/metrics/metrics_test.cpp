#include "meshseq/metrics/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

TEST(Metrics, KgErrorOfATinyCaseComputedByHand) {
  // Two vertices, two frames.
  //   frame 0: reference (0,0,0) (2,0,0)   test (0,0,0) (2,0,1)
  //   frame 1: reference (1,1,1) (1,3,1)   test equal to the reference
  // Per-frame means E(G): frame 0 (1, 0, 0), frame 1 (1, 2, 1).
  // ||G - E(G)||^2 = frame 0: (-1)^2 + 1^2 = 2; frame 1: (-1)^2 + 1^2 = 2; total 4.
  // ||G - G'||^2   = 1 (vertex 1, z, frame 0).
  // KG   = 100 * sqrt(1) / sqrt(4) = 50 %.
  // RMSE = sqrt(1 / (2 vertices x 2 frames)) = 0.5; max abs = 1.
  // PSNR: bounding box of reference frame 0 is (0,0,0)-(2,0,0), diagonal 2:
  //       20 log10(2 / 0.5) = 20 log10(4) = 12.0411998...
  ErrorAccumulator acc(2);
  acc.add_frame(std::vector<float>{0, 0, 0, 2, 0, 0}, std::vector<float>{0, 0, 0, 2, 0, 1});
  acc.add_frame(std::vector<float>{1, 1, 1, 1, 3, 1}, std::vector<float>{1, 1, 1, 1, 3, 1});
  ErrorMetrics m = acc.result();
  EXPECT_EQ(m.frames, 2u);
  EXPECT_EQ(m.vertices, 2u);
  EXPECT_DOUBLE_EQ(m.kg_error_percent, 50.0);
  EXPECT_DOUBLE_EQ(m.rmse, 0.5);
  EXPECT_DOUBLE_EQ(m.max_abs_error, 1.0);
  EXPECT_DOUBLE_EQ(m.bbox_diagonal, 2.0);
  EXPECT_NEAR(m.psnr_db, 12.041199826559248, 1e-12);
}

TEST(Metrics, IdenticalSequencesHaveZeroErrorAndInfinitePsnr) {
  Sequence s = testing::make_wave_sequence(5, 4, 6);
  auto a = make_memory_source(s), b = make_memory_source(s);
  auto m = compare_sequences(*a, *b);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->kg_error_percent, 0.0);
  EXPECT_EQ(m->rmse, 0.0);
  EXPECT_EQ(m->max_abs_error, 0.0);
  EXPECT_TRUE(std::isinf(m->psnr_db) && m->psnr_db > 0);
}

TEST(Metrics, ErrorGrowsWithTheOffsetAndMatchesTheDefinitions) {
  // A constant offset d on x of every vertex: ||G - G'|| = d sqrt(V F), so
  // rmse = d and KG = 100 d sqrt(V F) / ||G - E(G)||.
  Sequence ref = testing::make_wave_sequence(6, 6, 8);
  Sequence test = ref;
  const float d = 0.001f;
  for (size_t i = 0; i < test.positions.size(); i += 3) test.positions[i] += d;
  double spread = 0;
  for (uint32_t k = 0; k < 8; ++k) {
    auto f = ref.frame(k);
    for (int c = 0; c < 3; ++c) {
      double mean = 0;
      for (size_t i = c; i < f.size(); i += 3) mean += f[i];
      mean /= 36;
      for (size_t i = c; i < f.size(); i += 3) spread += (f[i] - mean) * (f[i] - mean);
    }
  }
  double error = 0, max_abs = 0;
  for (size_t i = 0; i < ref.positions.size(); ++i) {
    const double e = double(ref.positions[i]) - test.positions[i];
    error += e * e;
    max_abs = std::max(max_abs, std::fabs(e));
  }
  auto a = make_memory_source(ref), b = make_memory_source(test);
  auto m = compare_sequences(*a, *b);
  ASSERT_TRUE(m.ok());
  EXPECT_NEAR(m->kg_error_percent, 100 * std::sqrt(error / spread), 1e-9);
  EXPECT_NEAR(m->rmse, std::sqrt(error / (36 * 8)), 1e-12);
  EXPECT_NEAR(m->rmse, d, 1e-6);
  EXPECT_EQ(m->max_abs_error, max_abs);
}

TEST(Metrics, SequencesOfDifferentSizesAreRefused) {
  Sequence a = testing::make_wave_sequence(4, 4, 3), b = testing::make_wave_sequence(4, 4, 2);
  auto sa = make_memory_source(a), sb = make_memory_source(b);
  auto m = compare_sequences(*sa, *sb);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(m.status().message().find("reference 3 frames of 16 vertices, test 2 frames of 16"), std::string::npos)
      << m.status().message();
}

}  // namespace
}  // namespace meshseq
