// Regression tests for what the fuzz targets found in the codec (fuzz/,
// docs/ROBUSTNESS.md). Each replays the failing case in a minimal form; the
// fuzzer's own inputs are in fuzz/regressions/ (replayed by fuzz_replay_test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/testing/testing.h"

namespace meshseq::codec {
namespace {

class CollectSink final : public FrameSink {
 public:
  Status write_frame(std::span<const float> xyz) override {
    frames.insert(frames.end(), xyz.begin(), xyz.end());
    return {};
  }
  Status finish() override { return {}; }
  std::vector<float> frames;
};

// Encodes, decodes, and checks that the decoder's frames are the encoder's
// reconstruction; returns the decoded frames.
std::vector<float> round_trip(const Sequence& s, const EncoderOptions& o) {
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  CollectSink recon;
  auto r = encode_memory(*src, &bytes, o, &recon);
  EXPECT_TRUE(r.ok()) << r.status().message();
  auto d = Decoder::open(std::make_unique<MemoryByteSource>(bytes, "t.msq"));
  EXPECT_TRUE(d.ok()) << d.status().message();
  if (!r.ok() || !d.ok()) return {};
  const size_t stride = s.info.floats_per_frame();
  std::vector<float> out(stride * s.info.frame_count);
  for (uint32_t k = 0; k < s.info.frame_count; ++k) {
    Status st = (*d)->read_frame(k, std::span<float>(out).subspan(k * stride, stride));
    EXPECT_TRUE(st.ok()) << st.message();
  }
  EXPECT_EQ(recon.frames.size(), out.size());
  if (recon.frames.size() == out.size()) {
    EXPECT_EQ(std::memcmp(recon.frames.data(), out.data(), out.size() * sizeof(float)), 0)
        << "the decoder's frames differ from the encoder's reconstruction";
  }
  return out;
}

double max_error(const Sequence& s, const std::vector<float>& decoded) {
  double e = 0;
  for (size_t i = 0; i < decoded.size() && i < s.positions.size(); ++i) {
    e = std::max(e, std::fabs(double{decoded[i]} - s.positions[i]));
  }
  return decoded.size() == s.positions.size() ? e : INFINITY;
}

// fuzz/regressions/roundtrip/spatial-residual-beyond-2p20: the spatial coder
// wrote residuals of more than 2^20 steps as 2^20 (the magnitude it clamps
// for its contexts), so the decoder's values differed from the encoder's.
TEST(Robustness, SpatialResidualsBeyond2To20RoundTrip) {
  const CodingGraph graph = make_index_graph(2);
  std::vector<int32_t> values = {(1 << 21) * 16, -(1 << 25) * 16, 3 * 16, 5 * 16, 0, -((1 << 26) - 1) * 16};
  Predictors predictors = {0, 0, 0};  // kZero: the residual is the value
  SpatialFrame f;
  f.values = values.data();
  f.predictors = &predictors;
  const std::vector<uint8_t> bytes = encode_spatial(std::span<const SpatialFrame>(&f, 1), graph, true);
  std::vector<int32_t> decoded(values.size(), 0);
  Predictors decoded_predictors{};
  SpatialFrame d;
  d.values = decoded.data();
  d.predictors = &decoded_predictors;
  ASSERT_TRUE(decode_spatial(bytes, std::span<const SpatialFrame>(&d, 1), graph, true));
  EXPECT_EQ(decoded, values);

  // End to end: a mesh 1000 units from the origin at quality 14 (its first
  // LF value is 2^23 steps from the prediction 0).
  Sequence s = testing::make_wave_sequence(5, 4, 9);
  for (size_t i = 0; i < s.positions.size(); i += 3) s.positions[i] += 1000.0f;
  EncoderOptions o;
  o.quality = 14;
  o.gof = 4;
  o.levels = 2;
  const std::vector<float> out = round_trip(s, o);
  // One step of the first frame's diagonal (about 1.4) per level, generously.
  EXPECT_LT(max_error(s, out), 4 * 1.5 * std::exp2(-14.0));
}

}  // namespace
}  // namespace meshseq::codec
