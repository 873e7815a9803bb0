// Regression tests for what the fuzz targets found in the codec (fuzz/,
// docs/ROBUSTNESS.md). Each replays the failing case in a minimal form; the
// fuzzer's own inputs are in fuzz/regressions/ (replayed by fuzz_replay_test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"
#include "meshseq/codec/gof_coder.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/testing/testing.h"

namespace meshseq::codec {
namespace {

using testing::CollectSink;

// Encodes, decodes, and checks that the decoder's frames are the encoder's
// reconstruction; returns the decoded frames.
std::vector<float> round_trip(const Sequence& s, const EncoderOptions& o) {
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  CollectSink recon;
  auto r = encode_memory(*src, &bytes, o, &recon);
  EXPECT_TRUE(r.ok()) << r.status().message();
  auto d = Decoder::open(bytes, {}, "t.msq");
  EXPECT_TRUE(d.ok()) << d.status().message();
  if (!r.ok() || !d.ok()) return {};
  const size_t stride = s.info.floats_per_frame();
  std::vector<float> out(stride * s.info.frame_count);
  for (uint32_t k = 0; k < s.info.frame_count; ++k) {
    Status st = d->read_frame(k, std::span<float>(out).subspan(k * stride, stride));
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
  o.transform = TemporalTransform::kLifting;
  o.levels = 2;
  const std::vector<float> out = round_trip(s, o);
  // One step of the first frame's diagonal (about 1.4) per level, generously.
  EXPECT_LT(max_error(s, out), 4 * 1.5 * std::exp2(-14.0));
}

// Every step of a file is a positive number the decoder accepts (<= 2^80).
void expect_valid_steps(const std::vector<uint8_t>& bytes) {
  auto d = Decoder::open(bytes, {}, "t.msq");
  ASSERT_TRUE(d.ok()) << d.status().message();
  auto r = d->report();
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const auto& g : r->gofs) {
    for (float s : g.steps.lf) EXPECT_TRUE(std::isfinite(s) && s > 0 && s <= kMaxStep) << s;
    for (const auto& level : g.steps.hf) {
      for (float s : level) EXPECT_TRUE(std::isfinite(s) && s > 0 && s <= kMaxStep) << s;
    }
  }
}

std::vector<uint8_t> encode_bytes(const Sequence& s, const EncoderOptions& o) {
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  auto r = encode_memory(*src, &bytes, o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return bytes;
}

// fuzz/regressions/roundtrip/{first-frame-one-point-*,paper-quality-30}:
// steps from a bounding box of 0 (every vertex of frame 0 at one point),
// from --quality near 40, or for a mesh far from the origin, were finer than
// the decoder's value range allows (2^26 steps, 2^28 for the paper profile):
// every value was clamped and decoded wrong, or the paper profile's LF
// differences went beyond what the decoder accepts. The encoder now keeps
// every step above the largest value of its subband / 2^25 (2^27).
TEST(Robustness, StepsStayWithinTheDecodersRange) {
  for (Profile p : {Profile::kDefault, Profile::kPaper}) {
    Sequence s = testing::make_wave_sequence(5, 4, 9);
    for (uint32_t v = 0; v < s.info.vertex_count; ++v) {
      for (size_t a = 0; a < 3; ++a) s.positions[3 * v + a] = 0.0f;
    }
    for (size_t i = 0; i < s.positions.size(); ++i) s.positions[i] += 10.0f * static_cast<float>(1 + i % 3);
    EncoderOptions o;
    o.profile = p;
    o.clusters = 1;
    o.gof = 4;
    o.transform = TemporalTransform::kLifting;
    o.levels = 2;
    EXPECT_LT(max_error(s, round_trip(s, o)), 1e-4) << "first frame one point, profile " << int(p);

    Sequence w = testing::make_wave_sequence(5, 4, 9);
    o.quality = 39;
    EXPECT_LT(max_error(w, round_trip(w, o)), 1e-5) << "quality 39, profile " << int(p);
  }
}

// fuzz/regressions/roundtrip/{rate-unreachable-inf-step,paper-rate-zero-step*}:
// a rate target below what the framing alone costs drove the allocation to
// an infinite step (default profile) or one that rounds to 0 in float
// (paper profile); the decoder rightly refused those files.
TEST(Robustness, UnreachableRateTargetsGiveValidSteps) {
  auto scaled = [](uint32_t vertices, uint32_t frames, float scale) {
    Sequence s = testing::make_wave_sequence(vertices, 2, frames);
    for (float& x : s.positions) x *= scale;
    return s;
  };
  {
    const Sequence s = scaled(3, 32, 1e5f);
    EncoderOptions o;
    o.gof = 4;
    o.transform = TemporalTransform::kLifting;
    o.levels = 2;
    o.clusters = 4;
    o.compensation = false;
    o.target_bpvf = 0.4;
    expect_valid_steps(encode_bytes(s, o));
  }
  {
    const Sequence s = scaled(29, 32, 100.0f);
    EncoderOptions o;
    o.profile = Profile::kPaper;
    o.gof = 1;
    o.transform = TemporalTransform::kLifting;
    o.levels = 0;
    o.target_bpvf = 6.4;
    expect_valid_steps(encode_bytes(s, o));
  }
  {
    const Sequence s = scaled(27, 26, 5e5f);
    EncoderOptions o;
    o.profile = Profile::kPaper;
    o.gof = 8;
    o.transform = TemporalTransform::kLifting;
    o.levels = 2;
    o.clusters = 7;
    o.compensation = false;
    o.rate_plan = RatePlan::kGof;
    o.target_kg = 0.08;
    expect_valid_steps(encode_bytes(s, o));
  }
}

// A first frame of one point (bounding-box diagonal 0) gives no
// displacement step; with clusters (the paper profile's 4) the encoder still
// sent labels and wrote one cluster's vectors, and the decoder, expecting a
// vector per cluster, refused the file ("displacement vectors corrupt").
// Found by StepsStayWithinTheDecodersRange with the paper's default clusters.
TEST(Robustness, FirstFrameOfOnePointWithClustersDecodes) {
  Sequence s = testing::make_wave_sequence(5, 4, 9);
  for (uint32_t v = 0; v < s.info.vertex_count; ++v) {
    for (size_t a = 0; a < 3; ++a) s.positions[3 * v + a] = 0.5f;
  }
  for (Profile p : {Profile::kPaper, Profile::kDefault}) {
    EncoderOptions o;
    o.profile = p;
    o.clusters = 4;
    o.gof = 4;
    o.transform = TemporalTransform::kLifting;
    o.levels = 2;
    EXPECT_LT(max_error(s, round_trip(s, o)), 1e-4) << "profile " << int(p);
  }
}

// The displacement step is 2^-16 of the first frame's diagonal, so motion
// of more than 4096 diagonals (a first frame of nearly one point) made
// vectors beyond the decoder's +-2^28 (the encoder clamped at +-1e9), and
// the decoder refused the file. Vectors are now clamped to the decoder's
// range; the compensation stays exact (both sides apply the same vectors).
TEST(Robustness, DisplacementsStayWithinTheDecodersRange) {
  Sequence s;
  s.info.vertex_count = 4;
  s.info.frame_count = 5;
  s.connectivity = {4, {{0, 1, 2}, {0, 2, 3}}};
  s.positions.resize(4 * 3 * 5);
  for (uint32_t k = 0; k < 5; ++k) {
    for (uint32_t v = 0; v < 4; ++v) {
      for (uint32_t a = 0; a < 3; ++a) {
        s.positions[(k * 4 + v) * 3 + a] =
            (k == 0 ? 1e-6f * static_cast<float>(v) : static_cast<float>(k * (v + 1))) + a;
      }
    }
  }
  for (Profile p : {Profile::kPaper, Profile::kDefault}) {
    EncoderOptions o;
    o.profile = p;
    o.gof = 4;
    o.transform = TemporalTransform::kLifting;
    o.levels = 2;
    o.quality = 12;
    EXPECT_LT(max_error(s, round_trip(s, o)), 0.01) << "profile " << int(p);
  }
}

// fuzz/regressions/msq_decoder/step-near-float-max: the decoder took any
// finite positive step, so a crafted chunk with a step near FLT_MAX decoded
// to infinite coordinates. Steps are now at most kMaxStep (2^80), which keeps
// every reconstructed coordinate finite, and the encoder refuses coordinates
// beyond +-2^64 (kMaxCoordinate), for which it never needs a larger step.
TEST(Robustness, CoordinatesBeyondTheCodecsRangeAreRefused) {
  Sequence s = testing::make_wave_sequence(5, 4, 9);
  s.positions[3 * 7 + 1] = 3.0e19f;  // frame 0, vertex 7, y
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  auto r = encode_memory(*src, &bytes, EncoderOptions{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kLimitExceeded);
  EXPECT_NE(r.status().message().find("vertex 7"), std::string::npos) << r.status().message();

  // Just inside: a mesh 2^63 from the origin codes (coarsely) and decodes finite.
  Sequence far = testing::make_wave_sequence(5, 4, 9);
  for (size_t i = 0; i < far.positions.size(); i += 3) far.positions[i] += 0x1p63f;
  EncoderOptions o;
  o.gof = 4;
  o.transform = TemporalTransform::kLifting;
  o.levels = 2;
  const std::vector<uint8_t> far_bytes = encode_bytes(far, o);
  expect_valid_steps(far_bytes);
  const std::vector<float> out = round_trip(far, o);
  ASSERT_EQ(out.size(), far.positions.size());
  for (float x : out) ASSERT_TRUE(std::isfinite(x));
}

// No exception leaves the API: an allocation that fails inside the library
// (here sources that throw std::bad_alloc once `fail_after` reads have
// passed, as a failed allocation in them would) comes back as kOutOfMemory,
// and a decoder stays usable after one.
class FlakyByteSource final : public ByteSource {
 public:
  FlakyByteSource(std::vector<uint8_t> bytes, int fail_after) : bytes_(std::move(bytes)), left_(fail_after) {}
  uint64_t size() const override { return bytes_.size(); }
  Status read_at(uint64_t offset, std::span<uint8_t> dst) const override {
    if (left_-- == 0) throw std::bad_alloc();
    return MemoryByteSource(bytes_, name_).read_at(offset, dst);
  }
  const std::string& name() const override { return name_; }

 private:
  std::vector<uint8_t> bytes_;
  mutable int left_;
  std::string name_ = "flaky.msq";
};

class FlakyFrameSource final : public FrameSource {
 public:
  FlakyFrameSource(const Sequence& s, uint32_t fail_at) : inner_(make_memory_source(s)), fail_at_(fail_at) {}
  const SequenceInfo& info() const override { return inner_->info(); }
  const Connectivity* connectivity() const override { return inner_->connectivity(); }
  Status read_frame(uint32_t index, std::span<float> xyz) override {
    if (index == fail_at_) throw std::bad_alloc();
    return inner_->read_frame(index, xyz);
  }

 private:
  std::unique_ptr<FrameSource> inner_;
  uint32_t fail_at_;
};

TEST(Robustness, FailedAllocationsAreStatusesNotExceptions) {
  Sequence s = testing::make_wave_sequence(9, 4, 9);
  EncoderOptions o;
  o.gof = 4;
  o.transform = TemporalTransform::kLifting;
  o.levels = 2;
  const std::vector<uint8_t> bytes = encode_bytes(s, o);
  // Open fails at its first read, and at its third.
  for (int fail_after : {0, 2}) {
    auto d = Decoder::Impl::open(std::make_unique<FlakyByteSource>(bytes, fail_after), {});
    ASSERT_FALSE(d.ok());
    EXPECT_EQ(d.status().code(), StatusCode::kOutOfMemory);
    EXPECT_EQ(d.status().message(), "flaky.msq: out of memory");
  }
  // Opens, then the first GOF's chunk read fails; the next read succeeds and
  // gives the same frames as a fresh decoder.
  int reads_to_open = 0;
  for (;; ++reads_to_open) {
    if (Decoder::Impl::open(std::make_unique<FlakyByteSource>(bytes, reads_to_open), {}).ok()) break;
  }
  auto d = Decoder::Impl::open(std::make_unique<FlakyByteSource>(bytes, reads_to_open), {});
  ASSERT_TRUE(d.ok());
  std::vector<float> frame(s.info.floats_per_frame());
  Status st = (*d)->read_frame(5, frame);
  EXPECT_EQ(st.code(), StatusCode::kOutOfMemory) << st.message();
  ASSERT_TRUE((*d)->read_frame(5, frame).ok());
  auto fresh = Decoder::open(bytes, {}, "t.msq");
  ASSERT_TRUE(fresh.ok());
  std::vector<float> expected(s.info.floats_per_frame());
  ASSERT_TRUE(fresh->read_frame(5, expected).ok());
  EXPECT_EQ(frame, expected);

  // The encoder, copy_frames and read_all.
  FlakyFrameSource flaky(s, 6);
  std::vector<uint8_t> out;
  auto e = encode_memory(flaky, &out, o);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), StatusCode::kOutOfMemory);
  CollectSink sink;
  EXPECT_EQ(copy_frames(flaky, sink).code(), StatusCode::kOutOfMemory);
  EXPECT_EQ(read_all(flaky).status().code(), StatusCode::kOutOfMemory);
}

}  // namespace
}  // namespace meshseq::codec
