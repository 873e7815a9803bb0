// The public API (include/meshseq/meshseq.h), used as a user would: this
// file includes nothing of the library but the public header (and the test
// suite's temporary folders).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "meshseq/meshseq.h"
#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

// A grid of nx x ny vertices rippling over `frames` frames: positions
// (frames x vertices x 3) and its triangles.
struct Ripple {
  SequenceInfo info;
  std::vector<float> positions;
  std::vector<Triangle> faces;
};

Ripple make_ripple(uint32_t nx, uint32_t ny, uint32_t frames) {
  Ripple r;
  r.info.frame_count = frames;
  r.info.vertex_count = nx * ny;
  r.info.frame_rate = 30.0;
  for (uint32_t j = 0; j + 1 < ny; ++j) {
    for (uint32_t i = 0; i + 1 < nx; ++i) {
      const uint32_t a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      r.faces.push_back({a, b, d});
      r.faces.push_back({a, d, c});
    }
  }
  for (uint32_t t = 0; t < frames; ++t) {
    for (uint32_t j = 0; j < ny; ++j) {
      for (uint32_t i = 0; i < nx; ++i) {
        const float x = static_cast<float>(i), y = static_cast<float>(j), s = 0.15f * static_cast<float>(t);
        r.positions.push_back(x + 0.2f * std::sin(s + 0.3f * y));
        r.positions.push_back(y + 0.1f * std::cos(0.7f * s));
        r.positions.push_back(std::sin(0.5f * x + s) * std::cos(0.4f * y - 0.5f * s));
      }
    }
  }
  return r;
}

bool same_bits(std::span<const float> a, std::span<const float> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Encoded from memory, the file decodes GOF by GOF, frame by frame in order,
// and frame by frame after seeks, each bit for bit the encoder's
// reconstruction, with threads and without.
TEST(PublicApi, DecodesGofByGofFrameByFrameAndAfterSeeksAsTheEncoderReconstructed) {
  const Ripple r = make_ripple(9, 7, 45);
  for (Profile profile : {Profile::kDefault, Profile::kPaper}) {
    EncodeOptions o;
    o.profile = profile;
    o.gof = 8;
    o.transform = TemporalTransform::kLifting;
    o.levels = 3;
    o.target_kg = 0.5;
    std::vector<uint8_t> bytes;
    std::vector<float> recon;
    auto result = encode(r.info, r.positions, r.faces, o, &bytes, &recon);
    ASSERT_TRUE(result.ok()) << result.status().message();
    ASSERT_EQ(result->bytes, bytes.size());
    ASSERT_EQ(recon.size(), r.positions.size());
    EXPECT_NEAR(result->bpvf, 8.0 * static_cast<double>(bytes.size()) / (45.0 * 63.0), 1e-12);
    EXPECT_GT(result->error.kg_error_percent, 0.0);
    EXPECT_LT(result->error.kg_error_percent, 1.0);
    const size_t stride = r.info.floats_per_frame();
    for (uint32_t threads : {1u, 2u}) {
      DecodeOptions d;
      d.threads = threads;
      auto decoder = Decoder::open(bytes, d, "ripple.msq");
      ASSERT_TRUE(decoder.ok()) << decoder.status().message();
      const Header& h = decoder->header();
      EXPECT_EQ(h.frame_count, 45u);
      EXPECT_EQ(h.vertex_count, 63u);
      EXPECT_EQ(h.face_count, r.faces.size());
      EXPECT_EQ(h.frame_rate, 30.0);
      EXPECT_EQ(h.profile, profile);
      EXPECT_EQ(h.gof_size, 8u);
      EXPECT_EQ(h.gof_count, 6u);
      EXPECT_EQ(h.levels, 3u);
      EXPECT_EQ(decoder->faces().size(), r.faces.size());
      EXPECT_EQ(decoder->bytes(), bytes.size());
      // GOF by GOF.
      for (uint32_t g = 0; g < h.gof_count; ++g) {
        auto frames = decoder->decode_gof(g);
        ASSERT_TRUE(frames.ok()) << frames.status().message();
        const uint32_t first = g * h.gof_size, count = std::min(h.gof_size, h.frame_count - first);
        ASSERT_TRUE(same_bits(*frames, std::span<const float>(recon).subspan(first * stride, count * stride))) << g;
      }
      // Frame by frame, in order and after seeks.
      std::vector<uint32_t> order(45);
      for (uint32_t k = 0; k < 45; ++k) order[k] = k;
      std::vector<uint32_t> seeks = order;
      std::shuffle(seeks.begin(), seeks.end(), std::mt19937(7));
      auto fresh = Decoder::open(bytes, d, "ripple.msq");
      ASSERT_TRUE(fresh.ok());
      std::vector<float> frame(stride);
      for (const auto* list : {&order, &seeks}) {
        for (uint32_t k : *list) {
          ASSERT_TRUE(fresh->read_frame(k, frame).ok());
          ASSERT_TRUE(same_bits(frame, std::span<const float>(recon).subspan(k * stride, stride))) << k;
        }
      }
      // The GOF holding a frame as a block.
      uint32_t first = 0;
      auto block = fresh->read_block(20, &first);
      ASSERT_TRUE(block.ok());
      EXPECT_EQ(first, 16u);
      EXPECT_TRUE(same_bits(*block, std::span<const float>(recon).subspan(16 * stride, 8 * stride)));
    }
  }
}

// A KLT file is read in blocks of a few frames of a window (made on demand,
// the next one ahead): block by block in order, frame by frame after seeks,
// window by window and mixed, each bit for bit the encoder's reconstruction,
// on one thread and on several. The mesh is large enough that a window
// holds several blocks.
TEST(PublicApi, KltFileDecodesInBlocksAsTheEncoderReconstructed) {
  const Ripple r = make_ripple(160, 140, 45);
  EncodeOptions o;
  o.transform = TemporalTransform::kKlt;
  o.window = 20;
  o.target_kg = 0.5;
  std::vector<uint8_t> bytes;
  std::vector<float> recon;
  auto result = encode(r.info, r.positions, r.faces, o, &bytes, &recon);
  ASSERT_TRUE(result.ok()) << result.status().message();
  // The encoder's threads do not change the file.
  EncodeOptions one_thread = o;
  one_thread.threads = 1;
  std::vector<uint8_t> bytes_one_thread;
  ASSERT_TRUE(encode(r.info, r.positions, r.faces, one_thread, &bytes_one_thread, nullptr).ok());
  EXPECT_EQ(bytes_one_thread, bytes);
  const size_t stride = r.info.floats_per_frame();
  auto recon_frames = [&](uint32_t first, uint32_t count) {
    return std::span<const float>(recon).subspan(first * stride, count * stride);
  };
  for (uint32_t threads : {1u, 2u, 3u}) {
    DecodeOptions d;
    d.threads = threads;
    auto decoder = Decoder::open(bytes, d, "ripple.msq");
    ASSERT_TRUE(decoder.ok()) << decoder.status().message();
    ASSERT_EQ(decoder->header().transform, TemporalTransform::kKlt);
    ASSERT_EQ(decoder->header().gof_count, 3u);
    // Blocks in order: consecutive, within a window, several per window.
    uint32_t blocks = 0;
    for (uint32_t k = 0; k < 45;) {
      uint32_t first = 0;
      auto block = decoder->read_block(k, &first);
      ASSERT_TRUE(block.ok()) << block.status().message();
      ASSERT_EQ(first, k);
      const uint32_t count = static_cast<uint32_t>(block->size() / stride);
      ASSERT_GT(count, 0u);
      ASSERT_LE(count, 20u - k % 20);
      ASSERT_TRUE(same_bits(*block, recon_frames(k, count))) << k;
      k += count;
      ++blocks;
    }
    EXPECT_GT(blocks, 3u);
    // A block asked for by a frame inside it, then windows whole, mixed with blocks.
    uint32_t first = 0;
    auto block = decoder->read_block(33, &first);
    ASSERT_TRUE(block.ok());
    EXPECT_LE(first, 33u);
    EXPECT_GE(first, 20u);
    EXPECT_TRUE(same_bits(*block, recon_frames(first, static_cast<uint32_t>(block->size() / stride))));
    for (uint32_t g : {2u, 0u, 1u}) {
      auto frames = decoder->decode_gof(g);
      ASSERT_TRUE(frames.ok()) << frames.status().message();
      ASSERT_TRUE(same_bits(*frames, recon_frames(20 * g, std::min(20u, 45 - 20 * g)))) << g;
      block = decoder->read_block(44 - 7 * g, &first);
      ASSERT_TRUE(block.ok());
      EXPECT_TRUE(same_bits(*block, recon_frames(first, static_cast<uint32_t>(block->size() / stride))));
    }
    // Frame by frame in order, then after seeks.
    std::vector<uint32_t> seeks(45);
    for (uint32_t k = 0; k < 45; ++k) seeks[k] = k;
    std::vector<float> frame(stride);
    for (uint32_t k : seeks) {
      ASSERT_TRUE(decoder->read_frame(k, frame).ok());
      ASSERT_TRUE(same_bits(frame, recon_frames(k, 1))) << k;
    }
    std::shuffle(seeks.begin(), seeks.end(), std::mt19937(threads));
    for (uint32_t k : seeks) {
      ASSERT_TRUE(decoder->read_frame(k, frame).ok());
      ASSERT_TRUE(same_bits(frame, recon_frames(k, 1))) << k;
    }
  }
}

// A source of frames made on request (no sequence in memory), encoded into
// a file; the report of the encode is the decoder's report of the file.
class RippleSource final : public FrameSource {
 public:
  explicit RippleSource(const Ripple& r) : r_(r), faces_{r.info.vertex_count, r.faces} {}
  const SequenceInfo& info() const override { return r_.info; }
  const Connectivity* connectivity() const override { return &faces_; }
  Status read_frame(uint32_t index, std::span<float> xyz) override {
    if (index >= r_.info.frame_count) return Status(StatusCode::kInvalidArgument, "no such frame");
    const size_t stride = r_.info.floats_per_frame();
    std::copy_n(r_.positions.begin() + static_cast<std::ptrdiff_t>(index * stride), stride, xyz.begin());
    ++reads;
    return {};
  }
  uint32_t reads = 0;

 private:
  const Ripple& r_;
  Connectivity faces_;
};

class Collect final : public FrameSink {
 public:
  Status write_frame(std::span<const float> xyz) override {
    frames.insert(frames.end(), xyz.begin(), xyz.end());
    return {};
  }
  Status finish() override {
    finished = true;
    return {};
  }
  std::vector<float> frames;
  bool finished = false;
};

TEST(PublicApi, EncodesAFrameSourceIntoAFileWhoseReportIsTheEncodersReport) {
  const Ripple r = make_ripple(8, 6, 40);
  testing::TempDir dir;
  const std::string path = dir.file("ripple.msq");
  for (Profile profile : {Profile::kDefault, Profile::kPaper}) {
    RippleSource source(r);
    EncodeOptions o;
    o.profile = profile;
    o.gof = 16;
    o.transform = TemporalTransform::kLifting;
    o.target_bpvf = 4.0;
    o.keep_model = true;
    uint32_t last_done = 0, calls = 0;
    o.progress = [&](uint32_t done, uint32_t total) {
      EXPECT_GT(done, last_done);
      EXPECT_EQ(total, 40u);
      last_done = done;
      ++calls;
    };
    Collect recon;
    auto result = encode_file(source, o, path, true, &recon);
    ASSERT_TRUE(result.ok()) << result.status().message();
    EXPECT_TRUE(recon.finished);
    EXPECT_EQ(calls, 3u);
    EXPECT_EQ(last_done, 40u);
    EXPECT_EQ(result->bpvf, 8.0 * static_cast<double>(result->bytes) / (48.0 * 40.0));
    const BitReport& encoded = result->report;
    EXPECT_EQ(encoded.parts.total(), 8 * result->bytes);
    ASSERT_EQ(encoded.model.size(), 3u * (3 + 3 * 4));

    auto decoder = Decoder::open_file(path);
    ASSERT_TRUE(decoder.ok()) << decoder.status().message();
    EXPECT_EQ(decoder->bytes(), result->bytes);
    auto report = decoder->report();
    ASSERT_TRUE(report.ok()) << report.status().message();
    EXPECT_EQ(report->parts.header, encoded.parts.header);
    EXPECT_EQ(report->parts.connectivity, encoded.parts.connectivity);
    EXPECT_EQ(report->parts.permutation, encoded.parts.permutation);
    EXPECT_EQ(report->parts.compensation, encoded.parts.compensation);
    EXPECT_EQ(report->parts.lf, encoded.parts.lf);
    EXPECT_EQ(report->parts.hf, encoded.parts.hf);
    EXPECT_EQ(report->parts.model, encoded.parts.model);
    ASSERT_EQ(report->gofs.size(), encoded.gofs.size());
    for (size_t g = 0; g < encoded.gofs.size(); ++g) {
      EXPECT_EQ(report->gofs[g].first_frame, encoded.gofs[g].first_frame);
      EXPECT_EQ(report->gofs[g].frames, encoded.gofs[g].frames);
      EXPECT_EQ(report->gofs[g].bytes, encoded.gofs[g].bytes);
      EXPECT_EQ(report->gofs[g].steps.lf, encoded.gofs[g].steps.lf);
      EXPECT_EQ(report->gofs[g].steps.hf, encoded.gofs[g].steps.hf);
      EXPECT_EQ(report->gofs[g].lf_bytes, encoded.gofs[g].lf_bytes);
      EXPECT_EQ(report->gofs[g].hf_bytes, encoded.gofs[g].hf_bytes);
    }
    ASSERT_EQ(report->model.size(), encoded.model.size());
    for (size_t i = 0; i < encoded.model.size(); ++i) EXPECT_EQ(report->model[i].step, encoded.model[i].step) << i;
    EXPECT_EQ(report->model_rate_fits, profile == Profile::kDefault);

    // The Decoder is a FrameSource (copied out block by block) and a value.
    Decoder moved = std::move(*decoder);
    Collect decoded;
    std::vector<float> frame(moved.info().floats_per_frame());
    for (uint32_t k = 0; k < moved.info().frame_count; ++k) {
      ASSERT_TRUE(moved.read_frame(k, frame).ok());
      ASSERT_TRUE(decoded.write_frame(frame).ok());
    }
    EXPECT_TRUE(same_bits(decoded.frames, recon.frames));
  }
}

Status encode_status(const EncodeOptions& o) {
  const Ripple r = make_ripple(4, 4, 8);
  std::vector<uint8_t> bytes;
  return encode(r.info, r.positions, r.faces, o, &bytes).status();
}

// What cannot be decoded or encoded comes back as one clear Status.
TEST(PublicApi, BadFilesAndBadRequestsGiveClearStatuses) {
  const Ripple r = make_ripple(6, 5, 20);
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(encode(r.info, r.positions, r.faces, {}, &bytes).ok());

  const std::vector<uint8_t> junk(100, 0x5A);
  auto d = Decoder::open(junk, {}, "junk.msq");
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), StatusCode::kCorrupt);
  EXPECT_EQ(d.status().message(), "junk.msq: not a .msq file (bad magic at offset 0)");

  auto cut = Decoder::open(std::span<const uint8_t>(bytes).first(bytes.size() - 5), {}, "cut.msq");
  ASSERT_FALSE(cut.ok());
  EXPECT_EQ(cut.status().code(), StatusCode::kTruncated);
  EXPECT_EQ(cut.status().message().rfind("cut.msq: ", 0), 0u) << cut.status().message();

  testing::TempDir dir;
  auto missing = Decoder::open_file(dir.file("none.msq"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kIoError);

  DecodeOptions small;
  small.max_vertices = 10;
  auto limited = Decoder::open(bytes, small, "big.msq");
  ASSERT_FALSE(limited.ok());
  EXPECT_EQ(limited.status().code(), StatusCode::kLimitExceeded);

  auto ok = Decoder::open(bytes, {}, "t.msq");
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok->decode_gof(1).status().code(), StatusCode::kInvalidArgument);
  std::vector<float> frame(ok->info().floats_per_frame());
  EXPECT_EQ(ok->read_frame(20, frame).code(), StatusCode::kInvalidArgument);

  EncodeOptions both;
  both.target_bpvf = 2.0;
  both.target_kg = 0.2;
  Status s = encode_status(both);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "--bpvf and --kg cannot be combined");
  EXPECT_EQ(validate(both).message(), s.message());
  EncodeOptions gof;
  gof.gof = 12;
  gof.transform = TemporalTransform::kLifting;
  EXPECT_EQ(encode_status(gof).code(), StatusCode::kInvalidArgument);
  std::vector<uint8_t> out;
  EXPECT_EQ(encode(r.info, std::span<const float>(r.positions).first(10), r.faces, {}, &out).status().code(),
            StatusCode::kInvalidArgument);
  std::vector<float> nan = r.positions;
  nan[7] = NAN;
  EXPECT_EQ(encode(r.info, nan, r.faces, {}, &out).status().code(), StatusCode::kInvalidArgument);

  // An existing file is refused unless asked, and left as it was.
  const std::string path = dir.file("kept.msq");
  std::ofstream(path) << "precious";
  auto refused = encode_file(r.info, r.positions, r.faces, {}, path);
  ASSERT_FALSE(refused.ok());
  std::ifstream in(path);
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "precious");
  ASSERT_TRUE(encode_file(r.info, r.positions, r.faces, {}, path, true).ok());
  EXPECT_TRUE(Decoder::open_file(path).ok());
}

// A point cloud (no faces) and the vertex order dropped: the decoded
// frames are the reconstruction's, in the order the faces say.
TEST(PublicApi, PointCloudsAndTheCodersVertexOrder) {
  const Ripple r = make_ripple(5, 5, 12);
  std::vector<uint8_t> bytes;
  std::vector<float> recon;
  ASSERT_TRUE(encode(r.info, r.positions, {}, {}, &bytes, &recon).ok());
  auto cloud = Decoder::open(bytes);
  ASSERT_TRUE(cloud.ok());
  EXPECT_TRUE(cloud->faces().empty());
  auto g0 = cloud->decode_gof(0);
  ASSERT_TRUE(g0.ok());
  EXPECT_TRUE(same_bits(*g0, recon));

  EncodeOptions o;
  o.keep_vertex_order = false;
  auto result = encode(r.info, r.positions, r.faces, o, &bytes, &recon);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->report.parts.permutation, 0u);
  auto d = Decoder::open(bytes);
  ASSERT_TRUE(d.ok());
  auto frames = d->decode_gof(0);
  ASSERT_TRUE(frames.ok());
  EXPECT_TRUE(same_bits(*frames, recon));
}

}  // namespace
}  // namespace meshseq
