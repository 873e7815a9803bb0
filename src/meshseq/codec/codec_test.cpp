#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numeric>
#include <regex>

#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"
#include "meshseq/codec/format/container.h"
#include "meshseq/codec/format/gof_chunk.h"
#include "meshseq/core/crc32.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"

namespace meshseq::codec {
namespace {

using testing::CollectSink;

std::vector<float> decode_all(std::span<const uint8_t> bytes, Decoder** out = nullptr) {
  auto d = Decoder::open(bytes, {}, "test.msq");
  EXPECT_TRUE(d.ok()) << d.status().message();
  if (!d.ok()) return {};
  std::vector<float> all(d->info().floats_per_frame() * d->info().frame_count);
  for (uint32_t k = 0; k < d->info().frame_count; ++k) {
    Status s =
        d->read_frame(k, std::span<float>(all).subspan(k * d->info().floats_per_frame(), d->info().floats_per_frame()));
    EXPECT_TRUE(s.ok()) << s.message();
  }
  (void)out;
  return all;
}

struct Case {
  uint32_t frames;
  EncoderOptions options;
};

TEST(Codec, EncoderReconstructionEqualsDecoderOutputBitForBit) {
  std::vector<Case> cases;
  for (uint32_t frames : {1u, 2u, 3u, 31u, 33u, 67u}) {
    for (Profile p : {Profile::kPaper, Profile::kDefault}) {
      for (uint32_t clusters : {1u, 4u}) {
        EncoderOptions o;
        o.profile = p;
        o.clusters = clusters;
        o.gof = 16;
        o.transform = TemporalTransform::kLifting;
        o.quality = 9;
        cases.push_back({frames, o});
      }
    }
  }
  EncoderOptions whole;
  whole.gof = 0;
  whole.transform = TemporalTransform::kLifting;
  cases.push_back({45, whole});
  EncoderOptions nocomp;
  nocomp.compensation = false;
  nocomp.levels = 2;
  nocomp.gof = 8;
  nocomp.transform = TemporalTransform::kLifting;
  cases.push_back({29, nocomp});
  for (const Case& c : cases) {
    Sequence s = testing::make_wave_sequence(9, 7, c.frames);
    auto src = make_memory_source(s);
    std::vector<uint8_t> bytes;
    CollectSink recon;
    auto r = encode_memory(*src, &bytes, c.options, &recon);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_TRUE(recon.finished);
    EXPECT_EQ(r->bytes, bytes.size());
    std::vector<float> decoded = decode_all(bytes);
    ASSERT_EQ(decoded.size(), recon.frames.size());
    EXPECT_EQ(std::memcmp(decoded.data(), recon.frames.data(), decoded.size() * sizeof(float)), 0)
        << "frames " << c.frames << " profile " << int(c.options.profile) << " clusters "
        << c.options.clusters.value_or(0);
    // The reconstruction is close to the input (a loose bound; rate tests
    // are elsewhere).
    EXPECT_LT(r->error.kg_error_percent, 5.0) << "frames " << c.frames;
  }
}

TEST(Codec, RandomAccessEqualsSequentialDecoding) {
  Sequence s = testing::make_wave_sequence(8, 8, 70);
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  EncoderOptions o;
  o.gof = 16;
  o.transform = TemporalTransform::kLifting;
  ASSERT_TRUE(encode_memory(*src, &bytes, o).ok());
  std::vector<float> sequential = decode_all(bytes);
  auto d = Decoder::open(bytes, {}, "x.msq");
  ASSERT_TRUE(d.ok());
  const size_t stride = s.info.floats_per_frame();
  std::vector<float> frame(stride);
  for (uint32_t k : {69u, 3u, 40u, 16u, 15u, 48u, 0u, 33u}) {
    ASSERT_TRUE(d->read_frame(k, frame).ok());
    EXPECT_EQ(std::memcmp(frame.data(), sequential.data() + k * stride, stride * sizeof(float)), 0) << k;
  }
}

TEST(Codec, ErrorFallsAsQualityRises) {
  Sequence s = make_sample_animation({24, 20, 40});
  double previous = 1e9;
  uint64_t previous_bytes = 0;
  for (double q : {6.0, 8.0, 10.0, 12.0}) {
    for (Profile p : {Profile::kPaper, Profile::kDefault}) {
      auto src = make_memory_source(s);
      std::vector<uint8_t> bytes;
      EncoderOptions o;
      o.quality = q;
      o.profile = p;
      auto r = encode_memory(*src, &bytes, o);
      ASSERT_TRUE(r.ok());
      if (p == Profile::kPaper) {
        EXPECT_LT(r->error.kg_error_percent, previous) << q;
        EXPECT_GT(r->bytes, previous_bytes) << q;
        previous = r->error.kg_error_percent;
        previous_bytes = r->bytes;
      }
    }
  }
}

// Positions of the chunks of a file, read from its framing.
std::vector<size_t> chunk_offsets(const std::vector<uint8_t>& b) {
  std::vector<size_t> out;
  size_t o = kPreambleBytes;
  while (o + kChunkOverhead <= b.size() - kTrailerBytes) {
    out.push_back(o);
    uint32_t len;
    std::memcpy(&len, &b[o + 1], 4);
    o += kChunkOverhead + len;
  }
  EXPECT_EQ(o, b.size() - kTrailerBytes);
  return out;
}

Status open_and_decode(const std::vector<uint8_t>& bytes) {
  auto d = Decoder::open(bytes, {}, "bad.msq");
  if (!d.ok()) return d.status();
  std::vector<float> frame(d->info().floats_per_frame());
  for (uint32_t k = 0; k < d->info().frame_count; ++k) {
    MESHSEQ_RETURN_IF_ERROR(d->read_frame(k, frame));
  }
  return {};
}

TEST(Codec, DamagedFilesGiveClearErrors) {
  Sequence s = testing::make_wave_sequence(6, 5, 40);
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  EncoderOptions o;
  o.gof = 16;
  o.transform = TemporalTransform::kLifting;
  ASSERT_TRUE(encode_memory(*src, &bytes, o).ok());
  ASSERT_TRUE(open_and_decode(bytes).ok());
  const std::vector<size_t> chunks = chunk_offsets(bytes);
  ASSERT_EQ(chunks.size(), 2u + 3u + 1u);  // H, C, 3 GOFs, I
  // Truncated at every chunk boundary (and mid-chunk).
  for (size_t c : chunks) {
    for (size_t cut : {c, c + 3}) {
      std::vector<uint8_t> t(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
      Status st = open_and_decode(t);
      ASSERT_FALSE(st.ok()) << "cut at " << cut;
      EXPECT_NE(st.message().find("bad.msq"), std::string::npos) << st.message();
    }
  }
  // A flipped byte in each chunk: the CRC names the chunk and its offset.
  for (size_t c : chunks) {
    std::vector<uint8_t> f = bytes;
    f[c + 7] ^= 0x20;
    Status st = open_and_decode(f);
    ASSERT_FALSE(st.ok()) << "flip in chunk at " << c;
    EXPECT_NE(st.message().find("offset " + std::to_string(c)), std::string::npos) << st.message();
  }
  // Wrong version.
  std::vector<uint8_t> v = bytes;
  v[8] = static_cast<uint8_t>(kFormatVersion + 1);
  Status st = open_and_decode(v);
  EXPECT_EQ(st.code(), StatusCode::kUnsupported);
  EXPECT_NE(st.message().find("version " + std::to_string(kFormatVersion + 1)), std::string::npos) << st.message();
  // An older version (format 1 coded the paper profile's coefficients
  // differently) is named as such.
  v[8] = static_cast<uint8_t>(kOldestFormatVersion - 1);
  st = open_and_decode(v);
  EXPECT_EQ(st.code(), StatusCode::kUnsupported);
  EXPECT_NE(st.message().find("version " + std::to_string(kOldestFormatVersion - 1)), std::string::npos)
      << st.message();
  // Wrong magic.
  std::vector<uint8_t> m = bytes;
  m[1] = 'X';
  EXPECT_EQ(open_and_decode(m).code(), StatusCode::kCorrupt);
}

// The decoder's pipeline (decoding GOF g + 1 while g is returned) against
// the GOF-by-GOF decoder (threads = 1): equal frames and equal errors, in
// order and with jumps, for damaged streams whose chunk CRC is right.
std::unique_ptr<Decoder> open_with_threads(const std::vector<uint8_t>& bytes, uint32_t threads) {
  DecodeOptions limits;
  limits.threads = threads;
  auto d = Decoder::open(bytes, limits, "p.msq");
  EXPECT_TRUE(d.ok()) << d.status().message();
  return d.ok() ? std::make_unique<Decoder>(std::move(*d)) : nullptr;
}

// Reads `frames` in turn: each frame's values, or its error message.
std::vector<std::string> read_frames(Decoder& d, std::span<const uint32_t> frames) {
  std::vector<std::string> out;
  std::vector<float> xyz(d.info().floats_per_frame());
  for (uint32_t k : frames) {
    Status st = d.read_frame(k, xyz);
    out.push_back(st.ok() ? std::string(reinterpret_cast<const char*>(xyz.data()), xyz.size() * sizeof(float))
                          : "error: " + st.message());
  }
  return out;
}

size_t varint_size(uint64_t v) {
  size_t n = 1;
  for (; v >= 0x80; v >>= 7) ++n;
  return n;
}

// `bytes` with byte `at` of GOF g's chunk flipped and the chunk's CRC made
// right again (so the damage reaches the stream decoders).
std::vector<uint8_t> flip(const std::vector<uint8_t>& bytes, uint32_t g, size_t at) {
  const size_t chunk = chunk_offsets(bytes)[2 + g];
  uint32_t length = 0;
  std::memcpy(&length, &bytes[chunk + 1], 4);
  std::vector<uint8_t> out = bytes;
  out[at] ^= 0xA5;
  const uint32_t crc = crc32(std::span<const uint8_t>(out).subspan(chunk, 5 + size_t{length}));
  std::memcpy(&out[chunk + 5 + length], &crc, 4);
  return out;
}

// `bytes` with stream `stream` (0 LF, j HF level j) of GOF g damaged so that
// the stream decoder fails, the chunk's CRC made right again.
std::vector<uint8_t> damage_stream(const std::vector<uint8_t>& bytes, uint32_t g, uint32_t stream) {
  auto d = Decoder::open(bytes, {}, "p.msq");
  EXPECT_TRUE(d.ok());
  auto report = d->report();
  EXPECT_TRUE(report.ok());
  const GofReport& info = report->gofs[g];
  const size_t chunk = chunk_offsets(bytes)[2 + g];
  uint32_t length = 0;
  std::memcpy(&length, &bytes[chunk + 1], 4);
  // Streams run to the end of the payload: HF 1..L last.
  size_t end = chunk + 5 + length;
  for (size_t j = info.hf_bytes.size(); j > stream; --j)
    end -= info.hf_bytes[j - 1] + varint_size(info.hf_bytes[j - 1]);
  const size_t size = stream == 0 ? info.lf_bytes : info.hf_bytes[stream - 1];
  EXPECT_GT(size, 4u);
  for (size_t at = end - size; at < end; ++at) {
    const std::vector<uint8_t> out = flip(bytes, g, at);
    std::vector<uint8_t> payload(out.begin() + static_cast<std::ptrdiff_t>(chunk + 5),
                                 out.begin() + static_cast<std::ptrdiff_t>(chunk + 5 + length));
    auto parsed =
        start_gof_decoding(payload, d->impl().file_header(), g, {}, d->impl().coding_graph(), DecodeDepth::kFraming);
    EXPECT_TRUE(parsed.ok());
    // Kept when the GOF-by-GOF decoder fails on this stream.
    auto fresh = open_with_threads(out, 1);
    const uint32_t frame = g * d->impl().file_header().gof_size;
    const std::vector<uint32_t> one = {frame};
    const std::string what = stream == 0 ? "LF stream corrupt" : fmt::format("HF level {} stream corrupt", stream);
    if (read_frames(*fresh, one)[0].find(what) != std::string::npos) return out;
  }
  ADD_FAILURE() << "no damage of GOF " << g << " stream " << stream << " is detected";
  return bytes;
}

TEST(Codec, PipelinedDecodingEqualsGofByGofDecoding) {
  Sequence s = testing::make_wave_sequence(8, 8, 70);
  for (Profile profile : {Profile::kDefault, Profile::kPaper}) {
    auto src = make_memory_source(s);
    std::vector<uint8_t> bytes;
    EncoderOptions o;
    o.gof = 8;
    o.transform = TemporalTransform::kLifting;
    o.levels = 3;
    o.profile = profile;
    ASSERT_TRUE(encode_memory(*src, &bytes, o).ok());
    std::vector<uint32_t> in_order(70), jumps;
    std::iota(in_order.begin(), in_order.end(), 0u);
    // Forward, back, skips, the last GOF, repeats.
    for (uint32_t k : {0u, 9u, 17u, 8u, 25u, 40u, 41u, 56u, 69u, 3u, 62u, 63u, 64u, 24u, 33u, 34u}) jumps.push_back(k);
    const auto clean = read_frames(*open_with_threads(bytes, 1), in_order);
    for (uint32_t threads : {2u, 3u}) {
      EXPECT_EQ(read_frames(*open_with_threads(bytes, threads), in_order), clean) << threads;
      const auto jumped = read_frames(*open_with_threads(bytes, threads), jumps);
      for (size_t i = 0; i < jumps.size(); ++i) EXPECT_EQ(jumped[i], clean[jumps[i]]) << "frame " << jumps[i];
    }
    // A damaged HF stream of GOF 3 fails GOF 3 alone; a damaged LF stream
    // also the GOFs whose frame 0 it carries.
    for (uint32_t stream : {0u, 1u, 3u}) {
      const std::vector<uint8_t> bad = damage_stream(bytes, 3, stream);
      const auto expected = read_frames(*open_with_threads(bad, 1), in_order);
      for (uint32_t k = 0; k < 70; ++k) {
        if (k < 24 || (stream > 0 && k >= 32)) {
          EXPECT_EQ(expected[k], clean[k]) << "frame " << k << " stream " << stream;
        } else if (k < 32 || profile == Profile::kDefault || k < 40) {
          EXPECT_NE(expected[k].find("p.msq: GOF 3"), std::string::npos) << k << ": " << expected[k].substr(0, 80);
        } else {
          EXPECT_EQ(expected[k], clean[k]) << "frame " << k << " stream " << stream;  // the paper's LF: chunk 4 alone
        }
      }
      EXPECT_EQ(read_frames(*open_with_threads(bad, 2), in_order), expected) << "stream " << stream;
      const auto jumped = read_frames(*open_with_threads(bad, 2), jumps);
      const auto jumped_alone = read_frames(*open_with_threads(bad, 1), jumps);
      EXPECT_EQ(jumped, jumped_alone) << "stream " << stream;
    }
  }
}

// Tiny GOFs make the jobs of one GOF and the set-up of the next overlap in
// every possible way: the LF job of GOF g hands frame 0 to GOF g + 1 whether
// it finishes before or after g + 1 is set up (a lost hand-over once left
// the paper profile's frame 0 at zero and hung the default profile).
TEST(Codec, PipelinedDecodingOfTinyGofsIsExactEveryTime) {
  Sequence s = testing::make_wave_sequence(3, 4, 41);
  for (Profile profile : {Profile::kDefault, Profile::kPaper}) {
    auto src = make_memory_source(s);
    std::vector<uint8_t> bytes;
    EncoderOptions o;
    o.gof = 2;
    o.transform = TemporalTransform::kLifting;
    o.levels = 1;
    o.profile = profile;
    ASSERT_TRUE(encode_memory(*src, &bytes, o).ok());
    std::vector<uint32_t> in_order(41);
    std::iota(in_order.begin(), in_order.end(), 0u);
    const auto clean = read_frames(*open_with_threads(bytes, 1), in_order);
    int wrong = 0;
    for (int run = 0; run < 400 && wrong == 0; ++run) {
      wrong += read_frames(*open_with_threads(bytes, 2), in_order) != clean;
    }
    EXPECT_EQ(wrong, 0) << (profile == Profile::kPaper ? "paper" : "default");
  }
}

// A damaged stream is named with the place its decoder stopped: the frame
// (numbered in the sequence, within the GOF or its look-ahead), the vertex
// and the axis where the check concerns them, and why; or, when every
// symbol decoded, what is wrong with its end. The GOF-by-GOF decoder and the
// pipeline say the same.
TEST(Codec, CorruptStreamsNameTheirStreamFrameVertexAndAxis) {
  Sequence s = testing::make_wave_sequence(7, 6, 40);
  const uint32_t g = 1, gof = 16;
  for (Profile profile : {Profile::kDefault, Profile::kPaper}) {
    auto src = make_memory_source(s);
    std::vector<uint8_t> bytes;
    EncoderOptions o;
    o.gof = gof;
    o.transform = TemporalTransform::kLifting;
    o.profile = profile;
    o.quality = 11;
    ASSERT_TRUE(encode_memory(*src, &bytes, o).ok());
    auto d = Decoder::open(bytes, {}, "p.msq");
    ASSERT_TRUE(d.ok());
    auto report = d->report();
    ASSERT_TRUE(report.ok());
    const GofReport& info = report->gofs[g];
    const size_t chunk = chunk_offsets(bytes)[2 + g];
    uint32_t length = 0;
    std::memcpy(&length, &bytes[chunk + 1], 4);
    for (uint32_t stream : {0u, 1u, 4u}) {
      size_t end = chunk + 5 + length;
      for (size_t j = info.hf_bytes.size(); j > stream; --j) {
        end -= info.hf_bytes[j - 1] + varint_size(info.hf_bytes[j - 1]);
      }
      const size_t size = stream == 0 ? info.lf_bytes : info.hf_bytes[stream - 1];
      const std::string name = stream == 0 ? "LF" : fmt::format("HF level {}", stream);
      const std::regex place("p\\.msq: GOF 1 \\(offset [0-9]+\\): GOF " + name +
                             " stream corrupt at (frame ([0-9]+)(, vertex ([0-9]+))?(, [xyz])?|its end): .+");
      int positioned = 0, failed = 0;
      for (size_t at = end - size; at < end; ++at) {
        const std::vector<uint8_t> bad = flip(bytes, g, at);
        const std::vector<uint32_t> frame = {g * gof};
        const std::string alone = read_frames(*open_with_threads(bad, 1), frame)[0];
        if (alone.find("stream corrupt") == std::string::npos) continue;
        ++failed;
        std::smatch m;
        ASSERT_TRUE(std::regex_search(alone, m, place)) << alone;
        EXPECT_EQ(read_frames(*open_with_threads(bad, 2), frame)[0], alone);
        if (m[2].matched) {
          ++positioned;
          const uint32_t f = static_cast<uint32_t>(std::stoul(m[2].str()));
          EXPECT_GE(f, g * gof) << alone;
          EXPECT_LE(f, (g + 1) * gof) << alone;  // the look-ahead at most
          if (m[4].matched) {
            EXPECT_LT(std::stoul(m[4].str()), s.info.vertex_count) << alone;
          }
        }
      }
      EXPECT_GT(failed, 0) << name;
      // The default profile's checks (predictor symbols, residual and value
      // ranges) trip inside the stream; the paper's coder accepts nearly any
      // symbols, and its damage shows at the stream's end.
      if (profile == Profile::kDefault) {
        EXPECT_GT(positioned, 0) << name << ": no damage located";
      }
    }
  }
}

// The labels and displacement vectors of the paper profile's clusters.
TEST(Codec, CorruptCompensationStreamsNameThePlace) {
  Sequence s = testing::make_wave_sequence(8, 6, 20);
  auto src = make_memory_source(s);
  std::vector<uint8_t> bytes;
  EncoderOptions o;
  o.profile = Profile::kPaper;
  o.clusters = 4;
  ASSERT_TRUE(encode_memory(*src, &bytes, o).ok());
  const size_t chunk = chunk_offsets(bytes)[2];
  uint32_t length = 0;
  std::memcpy(&length, &bytes[chunk + 1], 4);
  const std::vector<uint8_t> payload(bytes.begin() + static_cast<std::ptrdiff_t>(chunk + 5),
                                     bytes.begin() + static_cast<std::ptrdiff_t>(chunk + 5 + length));
  auto d = Decoder::open(bytes, {}, "c.msq");
  ASSERT_TRUE(d.ok());
  auto c = parse_gof_chunk(payload, d->impl().file_header(), 0);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->cluster_mode, ClusterMode::kNew);
  const std::regex labels("GOF cluster labels corrupt at (vertex [0-9]+: label [0-9]+ of 4 clusters|its end: .+)");
  const std::regex vectors("GOF displacement vectors corrupt at (frame [0-9]+(, [xyz])?|its end): .+");
  int label_failures = 0, vector_failures = 0;
  const size_t labels_at = chunk + 5 + static_cast<size_t>(c->labels.data() - payload.data());
  for (size_t at = labels_at; at < labels_at + c->labels.size(); ++at) {
    Status st = open_and_decode(flip(bytes, 0, at));
    if (st.message().find("labels corrupt") == std::string::npos) continue;
    ++label_failures;
    EXPECT_TRUE(std::regex_search(st.message(), labels)) << st.message();
  }
  const size_t vectors_at = chunk + 5 + static_cast<size_t>(c->displacements.data() - payload.data());
  for (size_t at = vectors_at; at < vectors_at + c->displacements.size(); ++at) {
    Status st = open_and_decode(flip(bytes, 0, at));
    if (st.message().find("vectors corrupt") == std::string::npos) continue;
    ++vector_failures;
    EXPECT_TRUE(std::regex_search(st.message(), vectors)) << st.message();
  }
  EXPECT_GT(label_failures, 0);
  EXPECT_GT(vector_failures, 0);
}

}  // namespace
}  // namespace meshseq::codec

namespace meshseq::codec {
namespace {

// Without the permutation, the decoded vertices come in the connectivity
// coder's order, consistently in faces and frames.
TEST(Codec, DroppingTheVertexOrderRenumbersFacesAndFramesAlike) {
  Sequence s = make_sample_animation({12, 10, 20});
  auto src = make_memory_source(s);
  EncoderOptions o;
  o.keep_vertex_order = false;
  o.quality = 12;
  std::vector<uint8_t> bytes;
  CollectSink recon;
  auto r = encode_memory(*src, &bytes, o, &recon);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->report.parts.permutation, 0u);
  connectivity::EncodeOptions co;
  co.keep_vertex_order = false;
  auto enc = connectivity::encode(s.connectivity, co);
  ASSERT_TRUE(enc.ok());
  const std::vector<uint32_t>& to_input = enc->decoded_to_input;
  ASSERT_EQ(to_input.size(), s.info.vertex_count);
  auto d = Decoder::open(bytes, {}, "nv.msq");
  ASSERT_TRUE(d.ok()) << d.status().message();
  // Faces: the input's, renumbered.
  Connectivity mapped = *d->connectivity();
  for (Triangle& t : mapped.triangles) {
    for (uint32_t& v : t) v = to_input[v];
  }
  EXPECT_TRUE(same_faces(mapped, s.connectivity));
  // Frames: decoded vertex v is input vertex to_input[v], within the error.
  const size_t stride = s.info.floats_per_frame();
  std::vector<float> frame(stride);
  const double tolerance = 8 * r->header.bbox_diagonal * std::exp2(-12.0);
  for (uint32_t k = 0; k < s.info.frame_count; ++k) {
    ASSERT_TRUE(d->read_frame(k, frame).ok());
    ASSERT_EQ(std::memcmp(frame.data(), recon.frames.data() + k * stride, stride * sizeof(float)), 0);
    for (size_t v = 0; v < s.info.vertex_count; ++v) {
      for (size_t a = 0; a < 3; ++a) {
        ASSERT_NEAR(frame[3 * v + a], s.frame(k)[3 * size_t{to_input[v]} + a], tolerance) << k << " " << v;
      }
    }
  }
}

}  // namespace
}  // namespace meshseq::codec
