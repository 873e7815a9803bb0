#include "meshseq/codec/lifting.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "meshseq/codec/gof_layout.h"

namespace meshseq::codec {
namespace {

std::vector<float> random_signal(uint32_t frames, size_t stride, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<float> x(size_t{frames} * stride);
  // A smooth trajectory plus noise, so that coefficients are of all sizes.
  for (uint32_t t = 0; t < frames; ++t) {
    for (size_t i = 0; i < stride; ++i) x[t * stride + i] = std::sin(0.1f * t + i) + 0.01f * n(rng);
  }
  return x;
}

TEST(GofLayout, RolesOfFrames) {
  GofLayout g = make_gof_layout(8, 2, true);
  EXPECT_EQ(g.lf, (std::vector<uint32_t>{0, 4}));
  ASSERT_EQ(g.hf.size(), 2u);
  ASSERT_EQ(g.hf[0].size(), 4u);
  EXPECT_EQ(g.hf[0][3].t, 7u);
  EXPECT_EQ(g.hf[0][3].right, 8u);  // the look-ahead
  ASSERT_EQ(g.hf[1].size(), 2u);
  EXPECT_EQ(g.hf[1][1].t, 6u);
  EXPECT_EQ(g.hf[1][1].right, 8u);
  EXPECT_EQ(g.level_of(6), 2u);
  EXPECT_EQ(g.level_of(4), 0u);
  // Sequence end: symmetric extension, the right neighbour of the last odd
  // sample is the next-to-last sample of its level.
  GofLayout e = make_gof_layout(6, 2, false);
  EXPECT_EQ(e.lf, (std::vector<uint32_t>{0, 4}));
  EXPECT_EQ(e.hf[0][2].t, 5u);
  EXPECT_EQ(e.hf[0][2].right, 4u);
  EXPECT_EQ(e.hf[1][0].t, 2u);
  EXPECT_EQ(e.hf[1][0].right, 4u);
  // Length 1: nothing but LF.
  GofLayout one = make_gof_layout(1, 4, false);
  EXPECT_EQ(one.lf.size(), 1u);
  for (const auto& level : one.hf) EXPECT_TRUE(level.empty());
}

// The scan-based transform (GOF by GOF, each with its look-ahead frame)
// equals the whole-sequence transform bit for bit.
TEST(Lifting, ScanBasedEqualsWholeSequenceBitForBit) {
  const size_t stride = 6;
  for (uint32_t levels : {1u, 2u, 4u}) {
    for (uint32_t gof : {16u, 32u}) {
      for (uint32_t frames : {1u, 2u, 3u, 17u, 31u, 33u, 47u, 64u, 97u, 101u}) {
        std::vector<float> whole = random_signal(frames, stride, frames);
        const std::vector<float> original = whole;
        forward_lifting(whole, stride, make_gof_layout(frames, levels, false));
        for (uint32_t first = 0; first < frames; first += gof) {
          const uint32_t n = std::min(gof, frames - first);
          const bool lookahead = first + n < frames;
          std::vector<float> buf(original.begin() + first * stride,
                                 original.begin() + (first + n + (lookahead ? 1 : 0)) * stride);
          forward_lifting(buf, stride, make_gof_layout(n, levels, lookahead));
          ASSERT_EQ(std::memcmp(buf.data(), whole.data() + first * stride, n * stride * sizeof(float)), 0)
              << "frames " << frames << " gof " << gof << " levels " << levels << " first " << first;
        }
      }
    }
  }
}

TEST(Lifting, InverseReconstructsToFloatRounding) {
  const size_t stride = 9;
  for (uint32_t frames : {1u, 2u, 5u, 32u, 33u, 100u}) {
    for (bool lookahead : {false, true}) {
      const uint32_t levels = 4;
      const uint32_t n = lookahead ? 32 : frames;
      std::vector<float> x = random_signal(n + 1, stride, 3);
      const std::vector<float> original = x;
      GofLayout layout = make_gof_layout(n, levels, lookahead);
      forward_lifting(x, stride, layout);
      inverse_lifting(x, stride, layout);
      for (size_t i = 0; i < n * stride; ++i) {
        ASSERT_NEAR(x[i], original[i], 4 * std::numeric_limits<float>::epsilon() * (1 + std::abs(original[i])))
            << "index " << i;
      }
    }
  }
}

}  // namespace
}  // namespace meshseq::codec
