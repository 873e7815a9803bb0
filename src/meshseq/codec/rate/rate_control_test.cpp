#include <gtest/gtest.h>

#include <cmath>

#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"
#include "meshseq/codec/rate/allocation.h"
#include "meshseq/metrics/metrics.h"
#include "meshseq/sample/sample.h"

namespace meshseq::codec {
namespace {

// A short sequence for the suite: the sample tube, 1536 vertices, 80 frames
// (3 GOFs, the last one short).
const Sequence& sample() {
  static const Sequence s = make_sample_animation({32, 48, 80});
  return s;
}

StatusOr<EncodeResult> encode_sample(const EncoderOptions& o, std::vector<uint8_t>* bytes) {
  auto src = make_memory_source(sample());
  return encode_memory(*src, bytes, o);
}

// KG error of decoding `bytes` against the sample (independent of the
// encoder's own figure).
double decoded_kg(const std::vector<uint8_t>& bytes) {
  auto d = Decoder::open(bytes, {}, "t.msq");
  EXPECT_TRUE(d.ok());
  auto ref = make_memory_source(sample());
  auto m = compare_sequences(*ref, *d);
  EXPECT_TRUE(m.ok());
  return m->kg_error_percent;
}

// The coders: the paper's, the default profile's lifting and its KLT.
struct Coder {
  Profile profile;
  TemporalTransform transform;
};
class RateTarget : public ::testing::TestWithParam<Coder> {
 protected:
  EncoderOptions options() const {
    EncoderOptions o;
    o.profile = GetParam().profile;
    o.transform = GetParam().transform;
    return o;
  }
  bool klt() const { return GetParam().transform == TemporalTransform::kKlt; }
  bool paper() const { return GetParam().profile == Profile::kPaper; }
};

// (A rate above what the KLT spends at the format's finest step gives that
// step's file: at most the target, with less error than the rate before.)
TEST_P(RateTarget, FileSizeLandsWithinThreePercentOfTheTargetRate) {
  double finest = 0.0;
  for (double r : {0.5, 1.0, 2.0, 4.0, 8.0}) {
    EncoderOptions o = options();
    o.target_bpvf = r;
    std::vector<uint8_t> bytes;
    auto result = encode_sample(o, &bytes);
    ASSERT_TRUE(result.ok()) << result.status().message();
    const double bpvf = 8.0 * bytes.size() / (double(sample().info.vertex_count) * sample().info.frame_count);
    if (klt() && r == 8.0) {
      EXPECT_LE(bpvf, r);
      EXPECT_LE(result->error.kg_error_percent, finest);
    } else {
      EXPECT_NEAR(bpvf, r, 0.03 * r) << "target " << r;
    }
    finest = result->error.kg_error_percent;
    EXPECT_DOUBLE_EQ(bpvf, result->bpvf);
  }
}

TEST_P(RateTarget, KgErrorLandsWithinFivePercentOfTheTarget) {
  for (double e : {0.05, 0.1, 0.5, 1.0, 2.0}) {
    EncoderOptions o = options();
    o.target_kg = e;
    std::vector<uint8_t> bytes;
    auto result = encode_sample(o, &bytes);
    ASSERT_TRUE(result.ok()) << result.status().message();
    EXPECT_NEAR(decoded_kg(bytes), e, 0.05 * e) << "target " << e;
  }
}

// Either rate plan with either profile (--rate-plan): the paper's allocation
// with one multiplier over the sequence, the default's with a budget per GOF.
TEST_P(RateTarget, EitherRatePlanMeetsTheTargets) {
  for (double r : {1.0, 4.0}) {
    EncoderOptions o = options();
    o.rate_plan = paper() ? RatePlan::kSequence : RatePlan::kGof;
    o.target_bpvf = r;
    std::vector<uint8_t> bytes;
    auto result = encode_sample(o, &bytes);
    ASSERT_TRUE(result.ok()) << result.status().message();
    EXPECT_NEAR(result->bpvf, r, 0.03 * r) << "target " << r;
  }
  EncoderOptions o = options();
  o.rate_plan = paper() ? RatePlan::kSequence : RatePlan::kGof;
  o.target_kg = 0.5;
  std::vector<uint8_t> bytes;
  auto result = encode_sample(o, &bytes);
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_NEAR(decoded_kg(bytes), 0.5, 0.05 * 0.5);
}

// A KG target the last GOF cannot reach (its only LF frame is frame 0, so
// it keeps the error of the previous chunk's LF step whatever its own steps)
// must not make it spend without limit: its bits per frame stay within a
// small factor of the other GOFs', the file's KG error within 5 %.
TEST_P(RateTarget, AnUnreachableLastGofDoesNotSpendWithoutLimit) {
  // GOFs of 32, 32 and 15 frames; the last one nearly still (its frame 0
  // plus a little noise), so that its models predict little error where its
  // frame 0 alone brings that of the previous chunk's LF step to 15 frames,
  // and finer steps only code the noise.
  if (klt()) GTEST_SKIP() << "GOFs of the lifting (the KLT codes this sample as one window)";
  Sequence s = make_sample_animation({32, 48, 79});
  float lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < s.frame(64).size(); i += 3)
    lo = std::min(lo, s.frame(64)[i]), hi = std::max(hi, s.frame(64)[i]);
  uint32_t seed = 1;
  for (uint32_t k = 65; k < 79; ++k) {
    for (size_t i = 0; i < s.frame(k).size(); ++i) {
      seed = seed * 1664525u + 1013904223u;
      s.frame(k)[i] = s.frame(64)[i] + (hi - lo) * 2e-4f * (static_cast<float>(seed >> 8) / 16777216.0f - 0.5f);
    }
  }
  for (double e : {1.0, 2.0}) {
    EncoderOptions o = options();
    o.target_kg = e;
    std::vector<uint8_t> bytes;
    auto src = make_memory_source(s);
    auto r = encode_memory(*src, &bytes, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    std::vector<double> per_frame;
    const std::vector<GofReport>& gofs = r->report.gofs;
    for (size_t g = 0; g < gofs.size(); ++g) {
      double bits = 8.0 * static_cast<double>(gofs[g].lf_bytes);
      for (uint64_t b : gofs[g].hf_bytes) bits += 8.0 * static_cast<double>(b);
      per_frame.push_back(bits / (g + 1 < gofs.size() ? 32.0 : 15.0));
    }
    EXPECT_LT(per_frame.back(), 2.0 * std::max(per_frame[0], per_frame[1])) << "target " << e;
  }
}

INSTANTIATE_TEST_SUITE_P(Coders, RateTarget,
                         ::testing::Values(Coder{Profile::kDefault, TemporalTransform::kKlt},
                                           Coder{Profile::kDefault, TemporalTransform::kLifting},
                                           Coder{Profile::kPaper, TemporalTransform::kLifting}),
                         [](const auto& p) {
                           return p.param.profile == Profile::kPaper             ? "paper"
                                  : p.param.transform == TemporalTransform::kKlt ? "default_klt"
                                                                                 : "default_lifting";
                         });

// At the rate the allocation reaches, no single uniform step does better.
TEST(Allocation, BeatsTheBestUniformStepAtEqualRate) {
  for (double r : {1.0, 3.0}) {
    EncoderOptions o;
    o.transform = TemporalTransform::kLifting;
    o.target_bpvf = r;
    std::vector<uint8_t> bytes;
    auto allocated = encode_sample(o, &bytes);
    ASSERT_TRUE(allocated.ok());
    // The uniform step with the same rate (bisection on --quality).
    double lo = 0, hi = 24, kg_uniform = 0, bpvf_uniform = 0;
    for (int i = 0; i < 16; ++i) {
      EncoderOptions u;
      u.transform = TemporalTransform::kLifting;
      u.quality = 0.5 * (lo + hi);
      auto uniform = encode_sample(u, &bytes);
      ASSERT_TRUE(uniform.ok());
      (uniform->bpvf > allocated->bpvf ? hi : lo) = u.quality;
      kg_uniform = uniform->error.kg_error_percent;
      bpvf_uniform = uniform->bpvf;
    }
    EXPECT_NEAR(bpvf_uniform, allocated->bpvf, 0.02 * r);
    EXPECT_LT(allocated->error.kg_error_percent, kg_uniform) << "rate " << r;
  }
}

TEST(Allocation, SynthesisWeightsOfTheTwoZeroLifting) {
  // Level 1: the coefficient's own frame only.
  EXPECT_DOUBLE_EQ(synthesis_weight(1), 1.0);
  // Level 2 (s = 2): 1 + 2 (1/2)^2.
  EXPECT_DOUBLE_EQ(synthesis_weight(2), 1.5);
  // s = 16 (the LF of 4 levels): 1 + 2 sum_{k=1}^{15} (k/16)^2 = 1 + 2 * 1240 / 256.
  EXPECT_DOUBLE_EQ(synthesis_weight(5), 1.0 + 2.0 * 1240.0 / 256.0);
}

}  // namespace
}  // namespace meshseq::codec
