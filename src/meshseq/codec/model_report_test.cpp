// The allocation's report per subband (model, step, predicted and actual
// bits) and the optional 'M' chunk that keeps it in the file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"
#include "meshseq/codec/format/model_chunk.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"

namespace meshseq::codec {
namespace {

const Sequence& sample() {
  static const Sequence s = make_sample_animation({32, 48, 80});
  return s;
}

using testing::CollectSink;

StatusOr<EncodeResult> encode_sample(const EncoderOptions& o, std::vector<uint8_t>* bytes, FrameSink* recon = nullptr) {
  auto src = make_memory_source(sample());
  return encode_memory(*src, bytes, o, recon);
}

std::vector<float> decode_all(const std::vector<uint8_t>& bytes) {
  auto d = Decoder::open(bytes, {}, "t.msq");
  EXPECT_TRUE(d.ok()) << d.status().message();
  if (!d.ok()) return {};
  const size_t stride = d->info().floats_per_frame();
  std::vector<float> all(stride * d->info().frame_count);
  for (uint32_t k = 0; k < d->info().frame_count; ++k) {
    EXPECT_TRUE(d->read_frame(k, std::span<float>(all).subspan(k * stride, stride)).ok());
  }
  return all;
}

struct Mode {
  Profile profile;
  bool rate;  // --bpvf 2, else --kg 0.5
};

class SubbandReports : public ::testing::TestWithParam<Mode> {};

// Every subband of every GOF has a model, its step as coded, and predicted
// bits; the actual bits of the streams add up to the file's LF and HF bits,
// and the predictions are within a loose factor of them.
TEST_P(SubbandReports, PredictedAndActualBitsPerSubband) {
  EncoderOptions o;
  o.profile = GetParam().profile;
  o.transform = TemporalTransform::kLifting;
  if (GetParam().rate) {
    o.target_bpvf = 2.0;
  } else {
    o.target_kg = 0.5;
  }
  std::vector<uint8_t> bytes;
  auto r = encode_sample(o, &bytes);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const uint32_t gofs = r->header.gof_count, levels = r->header.levels;
  const size_t per_gof = 3 + 3 * size_t{levels};
  const BitReport& report = r->report;
  ASSERT_EQ(report.model.size(), gofs * per_gof);
  ASSERT_EQ(report.gofs.size(), gofs);
  EXPECT_EQ(report.model_rate_fits, o.profile == Profile::kDefault);
  uint64_t actual_total = 0;
  double predicted_total = 0;
  for (uint32_t g = 0; g < gofs; ++g) {
    const GofReport& gof = report.gofs[g];
    ASSERT_EQ(gof.hf_bytes.size(), levels);
    for (uint32_t level = 0; level <= levels; ++level) {
      const uint64_t actual_bits = 8 * (level == 0 ? gof.lf_bytes : gof.hf_bytes[level - 1]);
      double predicted = 0;
      // A subband without coefficients (the LF of a short last GOF, whose
      // only LF frame, frame 0, the previous chunk carries) has sigma 0; it
      // codes nothing but the stream's flush.
      const bool empty = actual_bits < 200;
      int zero = 0;
      for (uint32_t axis = 0; axis < 3; ++axis) {
        const SubbandReport& s = report.model[g * per_gof + (level == 0 ? axis : 3 + 3 * (level - 1) + axis)];
        EXPECT_EQ(s.gof, g);
        EXPECT_EQ(s.level, level);
        EXPECT_EQ(s.axis, axis);
        zero += s.sigma == 0.0;
        if (s.sigma == 0.0) {
          EXPECT_TRUE(empty) << g << " " << level << " " << axis;
        }
        EXPECT_GE(s.shape, 0.3);
        EXPECT_LE(s.shape, 2.5);
        if (o.profile == Profile::kDefault) {
          EXPECT_EQ(s.rate_sigma == 0.0, s.sigma == 0.0);
        } else {
          EXPECT_EQ(s.rate_sigma, 0.0);
        }
        EXPECT_EQ(s.step, level == 0 ? gof.steps.lf[axis] : gof.steps.hf[level - 1][axis]);
        EXPECT_GT(s.correction, 0.0);
        EXPECT_GE(s.predicted_bits, 0.0);
        predicted += s.predicted_bits;
      }
      // Only the last GOF's LF may be empty.
      if (zero) {
        EXPECT_TRUE(level == 0 && g + 1 == gofs);
      }
      const double actual = static_cast<double>(actual_bits);
      // Per stream: within a factor 3 where there is something to predict.
      if (actual > 2000) {
        EXPECT_GT(predicted, actual / 3) << "GOF " << g << " level " << level;
        EXPECT_LT(predicted, actual * 3) << "GOF " << g << " level " << level;
      }
      predicted_total += predicted;
      actual_total += actual_bits;
    }
  }
  uint64_t file_streams = report.parts.lf;
  for (uint64_t b : report.parts.hf) file_streams += b;
  EXPECT_EQ(actual_total, file_streams);
  // The decoder's count of the same streams.
  auto d = Decoder::open(bytes, {}, "t.msq");
  ASSERT_TRUE(d.ok());
  auto fr = d->report();
  ASSERT_TRUE(fr.ok());
  uint64_t decoder_streams = 0;
  for (const auto& gof : fr->gofs) {
    decoder_streams += 8 * gof.lf_bytes;
    for (uint64_t b : gof.hf_bytes) decoder_streams += 8 * b;
  }
  EXPECT_EQ(decoder_streams, file_streams);
  // Over the file, the corrected model is within 25 %.
  EXPECT_GT(predicted_total, 0.75 * static_cast<double>(actual_total));
  EXPECT_LT(predicted_total, 1.25 * static_cast<double>(actual_total));
}

INSTANTIATE_TEST_SUITE_P(Modes, SubbandReports,
                         ::testing::Values(Mode{Profile::kDefault, true}, Mode{Profile::kDefault, false},
                                           Mode{Profile::kPaper, true}, Mode{Profile::kPaper, false}),
                         [](const auto& p) {
                           return std::string(p.param.profile == Profile::kPaper ? "paper" : "default") +
                                  (p.param.rate ? "_bpvf" : "_kg");
                         });

TEST(SubbandReports, QualityModeHasStepsButNoModel) {
  EncoderOptions o;
  o.transform = TemporalTransform::kLifting;
  o.quality = 9;
  std::vector<uint8_t> bytes;
  auto r = encode_sample(o, &bytes);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->report.model.empty());
  EXPECT_FALSE(r->report.model_rate_fits);
  ASSERT_EQ(r->report.gofs.size(), r->header.gof_count);
  const float step = r->header.bbox_diagonal * std::exp2f(-9.0f);
  EXPECT_FLOAT_EQ(r->report.gofs[0].steps.lf[0], step);
  EXPECT_FLOAT_EQ(r->report.gofs[0].steps.hf[2][1], step);
  // --keep-model needs a model.
  o.keep_model = true;
  EXPECT_FALSE(encode_sample(o, &bytes).ok());
}

// --keep-model adds an 'M' chunk after the index, which decoders skip: with
// --kg (whose rate control does not depend on the file's tail) the file is
// the same file plus the chunk, and decodes to the same frames, equal to the
// encoder's reconstruction. `report()` reads the chunk back.
TEST(ModelChunk, DecodersSkipIt) {
  for (Profile profile : {Profile::kDefault, Profile::kPaper}) {
    EncoderOptions o;
    o.profile = profile;
    o.transform = TemporalTransform::kLifting;
    o.target_kg = 0.3;
    std::vector<uint8_t> plain, kept;
    auto a = encode_sample(o, &plain);
    ASSERT_TRUE(a.ok());
    EXPECT_EQ(a->report.parts.model, 0u);
    o.keep_model = true;
    CollectSink recon;
    auto b = encode_sample(o, &kept, &recon);
    ASSERT_TRUE(b.ok()) << b.status().message();
    const uint64_t chunk = model_chunk_bytes(b->header.gof_count, b->header.levels, profile == Profile::kDefault);
    ASSERT_EQ(kept.size(), plain.size() + chunk);
    EXPECT_EQ(b->report.parts.model, 8 * chunk);
    EXPECT_EQ(b->report.parts.total(), 8 * kept.size());
    // Same bytes up to the index's end; the chunk; the same trailer.
    const size_t split = plain.size() - kTrailerBytes;
    EXPECT_TRUE(std::equal(plain.begin(), plain.begin() + static_cast<std::ptrdiff_t>(split), kept.begin()));
    EXPECT_EQ(kept[split], static_cast<uint8_t>(ChunkType::kModel));
    EXPECT_TRUE(std::equal(plain.end() - kTrailerBytes, plain.end(), kept.end() - kTrailerBytes));

    const std::vector<float> from_plain = decode_all(plain), from_kept = decode_all(kept);
    ASSERT_EQ(from_kept.size(), recon.frames.size());
    EXPECT_EQ(std::memcmp(from_kept.data(), recon.frames.data(), recon.frames.size() * sizeof(float)), 0);
    EXPECT_EQ(from_plain, from_kept);

    auto d = Decoder::open(kept, {}, "t.msq");
    ASSERT_TRUE(d.ok());
    auto fr = d->report();
    ASSERT_TRUE(fr.ok()) << fr.status().message();
    EXPECT_EQ(fr->parts.model, 8 * chunk);
    EXPECT_EQ(fr->parts.total(), 8 * kept.size());
    EXPECT_EQ(fr->parts.header, b->report.parts.header);
    EXPECT_EQ(fr->model_rate_fits, b->report.model_rate_fits);
    const std::vector<SubbandReport>& model = fr->model;
    ASSERT_EQ(model.size(), b->report.model.size());
    for (size_t i = 0; i < model.size(); ++i) {
      const SubbandReport &x = model[i], &y = b->report.model[i];
      EXPECT_EQ(x.step, y.step);
      EXPECT_EQ(x.gof, y.gof);
      EXPECT_EQ(x.level, y.level);
      EXPECT_EQ(x.axis, y.axis);
      EXPECT_NEAR(x.sigma, y.sigma, 1e-3 * y.sigma);
      EXPECT_NEAR(x.shape, y.shape, 0.005);
      EXPECT_NEAR(x.rate_sigma, y.rate_sigma, 1e-3 * y.rate_sigma);
      EXPECT_NEAR(x.predicted_bits, y.predicted_bits, 1e-3 * y.predicted_bits + 1e-9);
      EXPECT_NEAR(x.correction, y.correction, 1e-3 * y.correction);
    }
    // A damaged model chunk does not stop decoding (its payload is not
    // read); the report finds it.
    std::vector<uint8_t> damaged = kept;
    damaged[split + 20] ^= 0x40;
    EXPECT_EQ(decode_all(damaged), from_plain);
    auto dd = Decoder::open(damaged, {}, "t.msq");
    ASSERT_TRUE(dd.ok());
    auto bad = dd->report();
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.status().message().find("CRC"), std::string::npos) << bad.status().message();
    // Bytes between the index and the trailer that are not one model chunk
    // are rejected as before.
    std::vector<uint8_t> wrong = kept;
    wrong[split + 1] ^= 1;  // its length
    EXPECT_FALSE(Decoder::open(wrong, {}, "t.msq").ok());
  }
}

// With --bpvf the chunk is part of the budget.
TEST(ModelChunk, CountsInTheRateTarget) {
  for (Profile profile : {Profile::kDefault, Profile::kPaper}) {
    for (double r : {0.5, 2.0}) {
      EncoderOptions o;
      o.profile = profile;
      o.target_bpvf = r;
      o.keep_model = true;
      o.transform = TemporalTransform::kLifting;
      std::vector<uint8_t> bytes;
      auto result = encode_sample(o, &bytes);
      ASSERT_TRUE(result.ok());
      EXPECT_NEAR(result->bpvf, r, 0.03 * r);
      EXPECT_EQ(8 * bytes.size(), result->report.parts.total());
    }
  }
}

TEST(ModelChunk, RoundTripAndRejects) {
  std::vector<SubbandReport> s;
  for (uint32_t g = 0; g < 2; ++g) {
    for (uint32_t b = 0; b < 6; ++b) {
      SubbandReport x;
      x.gof = g, x.level = b < 3 ? 0 : 1, x.axis = b % 3;
      x.sigma = 0.001 * (b + 1), x.shape = 0.3 + 0.2 * b, x.rate_sigma = 1e-5 * (g + 1);
      x.rate_shape = 1.5, x.predicted_bits = b == 5 ? 0.0 : 1000.0 * (b + 1), x.correction = x.level ? 0.8 : 1.25;
      s.push_back(x);
    }
  }
  const std::vector<uint8_t> p = serialize_model(s, 2, 1, true);
  EXPECT_EQ(p.size() + kChunkOverhead, model_chunk_bytes(2, 1, true));
  auto back = parse_model(p, 2, 1);
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->size(), s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    EXPECT_NEAR((*back)[i].sigma, s[i].sigma, 7e-4 * s[i].sigma);
    EXPECT_NEAR((*back)[i].shape, s[i].shape, 0.005);
    EXPECT_NEAR((*back)[i].predicted_bits, s[i].predicted_bits, 7e-4 * s[i].predicted_bits);
    EXPECT_NEAR((*back)[i].correction, s[i].correction, 7e-4);
  }
  EXPECT_EQ((*back)[5].predicted_bits, 0.0);
  EXPECT_FALSE(parse_model(p, 3, 1).ok());
  EXPECT_FALSE(parse_model(p, 2, 2).ok());
  EXPECT_FALSE(parse_model(std::span<const uint8_t>(p).first(p.size() - 1), 2, 1).ok());
  EXPECT_FALSE(parse_model({}, 2, 1).ok());
}

}  // namespace
}  // namespace meshseq::codec
