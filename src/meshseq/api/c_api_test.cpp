// The C API (meshseq/meshseq_c.h) as a C program uses it, checked against
// the C++ API it wraps; and every kind of bad input a caller can give it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <thread>

#include "meshseq/meshseq.h"
#include "meshseq/meshseq_c.h"
#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

// A small animated grid, encoded through the C API.
struct Encoded {
  Sequence seq;
  std::vector<uint32_t> faces;  // flat
  std::vector<uint8_t> bytes;
  msq_encode_result result{};
};

msq_sequence_info c_info(const SequenceInfo& i) { return {i.frame_count, i.vertex_count, i.frame_rate, 0.0}; }

std::vector<uint32_t> flat_faces(const Connectivity& c) {
  std::vector<uint32_t> f;
  for (const Triangle& t : c.triangles) f.insert(f.end(), t.begin(), t.end());
  return f;
}

Encoded encode_c(const msq_encode_options* options, uint32_t frames = 21) {
  Encoded e;
  e.seq = testing::make_wave_sequence(8, 6, frames);
  e.faces = flat_faces(e.seq.connectivity);
  const msq_sequence_info info = c_info(e.seq.info);
  uint8_t* data = nullptr;
  size_t size = 0;
  const msq_status s = msq_encode(&info, e.seq.positions.data(), e.faces.data(),
                                  static_cast<uint32_t>(e.faces.size() / 3), options, &data, &size, &e.result);
  EXPECT_EQ(s, MSQ_OK) << msq_last_error();
  EXPECT_STREQ(msq_last_error(), "");
  if (s == MSQ_OK) e.bytes.assign(data, data + size);
  msq_free(data);
  return e;
}

msq_encode_options small_gof_options() {
  msq_encode_options o;
  msq_encode_options_init(&o);
  o.gof = 8;
  o.levels = 3;
  o.transform = MSQ_TRANSFORM_LIFTING;
  o.target_kg = 0.5;
  o.threads = 1;
  return o;
}

// Decodes every frame GOF by GOF and, into the caller's buffer, frame by
// frame in a seeking order; both must agree.
std::vector<float> decode_c(const std::vector<uint8_t>& bytes, msq_header* header) {
  msq_decoder* d = nullptr;
  EXPECT_EQ(msq_decoder_open(bytes.data(), bytes.size(), nullptr, "grid.msq", &d), MSQ_OK) << msq_last_error();
  if (d == nullptr) return {};
  EXPECT_EQ(msq_decoder_header(d, header), MSQ_OK);
  const size_t stride = 3 * size_t{header->vertex_count};
  std::vector<float> frames(stride * header->frame_count);
  uint32_t next = 0;
  for (uint32_t g = 0; g < header->gof_count; ++g) {
    const float* p = nullptr;
    uint32_t first = 99, n = 0;
    EXPECT_EQ(msq_decoder_decode_gof(d, g, &p, &first, &n), MSQ_OK) << msq_last_error();
    EXPECT_EQ(first, next);
    std::memcpy(frames.data() + stride * first, p, stride * n * sizeof(float));
    next = first + n;
  }
  EXPECT_EQ(next, header->frame_count);
  std::vector<float> xyz(stride);
  for (uint32_t k = header->frame_count; k-- > 0;) {
    EXPECT_EQ(msq_decoder_read_frame(d, k, xyz.data(), xyz.size()), MSQ_OK) << msq_last_error();
    EXPECT_EQ(std::memcmp(xyz.data(), frames.data() + stride * k, stride * sizeof(float)), 0) << "frame " << k;
  }
  msq_decoder_close(d);
  return frames;
}

// The C API encodes exactly what the C++ API does with the same options,
// and decodes what the C++ decoder gives, bit for bit.
TEST(CApi, MatchesTheCppApiBitForBit) {
  const msq_encode_options o = small_gof_options();
  const Encoded e = encode_c(&o);
  ASSERT_FALSE(e.bytes.empty());
  EXPECT_EQ(e.result.bytes, e.bytes.size());
  EXPECT_GT(e.result.kg_error_percent, 0.0);
  EXPECT_LT(e.result.kg_error_percent, 0.6);
  EXPECT_NEAR(e.result.bpvf, 8.0 * e.bytes.size() / (21.0 * 48.0), 1e-9);

  EncodeOptions cpp;
  cpp.gof = 8;
  cpp.levels = 3;
  cpp.transform = TemporalTransform::kLifting;
  cpp.target_kg = 0.5;
  cpp.threads = 1;
  std::vector<uint8_t> cpp_bytes;
  std::vector<float> recon;
  auto r = encode(e.seq.info, e.seq.positions, e.seq.connectivity.triangles, cpp, &cpp_bytes, &recon);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(cpp_bytes, e.bytes);
  EXPECT_EQ(r->error.kg_error_percent, e.result.kg_error_percent);

  msq_header h{};
  const std::vector<float> frames = decode_c(e.bytes, &h);
  ASSERT_EQ(frames.size(), recon.size());
  EXPECT_EQ(std::memcmp(frames.data(), recon.data(), recon.size() * sizeof(float)), 0);

  auto cpp_decoder = Decoder::open(e.bytes);
  ASSERT_TRUE(cpp_decoder.ok());
  const Header& ch = cpp_decoder->header();
  EXPECT_EQ(h.format_version, ch.format_version);
  EXPECT_EQ(h.frame_count, 21u);
  EXPECT_EQ(h.vertex_count, 48u);
  EXPECT_EQ(h.face_count, e.faces.size() / 3);
  EXPECT_EQ(h.gof_size, 8u);
  EXPECT_EQ(h.gof_count, 3u);
  EXPECT_EQ(h.levels, 3u);
  EXPECT_EQ(h.clusters, ch.clusters);
  EXPECT_EQ(h.profile, MSQ_PROFILE_DEFAULT);
  EXPECT_EQ(h.compensation, 1u);
  EXPECT_EQ(h.frame_rate, 25.0);
  EXPECT_EQ(h.bbox_diagonal, ch.bbox_diagonal);

  msq_decoder* d = nullptr;
  ASSERT_EQ(msq_decoder_open(e.bytes.data(), e.bytes.size(), nullptr, nullptr, &d), MSQ_OK);
  const uint32_t* faces = nullptr;
  uint32_t face_count = 0;
  ASSERT_EQ(msq_decoder_faces(d, &faces, &face_count), MSQ_OK);
  ASSERT_EQ(face_count, ch.face_count);
  EXPECT_EQ(std::memcmp(faces, cpp_decoder->faces().data(), face_count * 3 * sizeof(uint32_t)), 0);
  msq_decoder_close(d);
}

// msq_encode_options_init gives the tool's defaults (NULL options too), and
// every option reaches the encoder: the paper profile, a rate target, no
// compensation, the coder's vertex order.
TEST(CApi, OptionsAreTheTools) {
  msq_encode_options defaults;
  msq_encode_options_init(&defaults);
  EXPECT_EQ(encode_c(nullptr, 40).bytes, encode_c(&defaults, 40).bytes);

  msq_encode_options o = defaults;
  o.profile = MSQ_PROFILE_PAPER;
  o.target_bpvf = 6.0;
  o.gof = 16;
  o.compensation = 0;
  o.keep_vertex_order = 0;
  o.clusters = 2;
  o.threads = 2;
  const Encoded e = encode_c(&o, 40);
  ASSERT_FALSE(e.bytes.empty());
  EncodeOptions cpp;
  cpp.profile = Profile::kPaper;
  cpp.target_bpvf = 6.0;
  cpp.gof = 16;
  cpp.compensation = false;
  cpp.keep_vertex_order = false;
  cpp.clusters = 2;
  std::vector<uint8_t> cpp_bytes;
  ASSERT_TRUE(encode(e.seq.info, e.seq.positions, e.seq.connectivity.triangles, cpp, &cpp_bytes).ok());
  EXPECT_EQ(cpp_bytes, e.bytes);
  msq_header h{};
  decode_c(e.bytes, &h);
  EXPECT_EQ(h.profile, MSQ_PROFILE_PAPER);
  EXPECT_EQ(h.compensation, 0u);
  EXPECT_EQ(h.clusters, 2u);
}

// With copy_input the caller's buffer may be reused at once.
TEST(CApi, CopyInputOwnsItsBytes) {
  const msq_encode_options o = small_gof_options();
  const Encoded e = encode_c(&o);
  msq_header h{};
  const std::vector<float> expected = decode_c(e.bytes, &h);
  std::vector<uint8_t> scratch = e.bytes;
  msq_decode_options d;
  msq_decode_options_init(&d);
  d.copy_input = 1;
  d.threads = 2;
  msq_decoder* dec = nullptr;
  ASSERT_EQ(msq_decoder_open(scratch.data(), scratch.size(), &d, "copied.msq", &dec), MSQ_OK);
  std::fill(scratch.begin(), scratch.end(), uint8_t{0xA5});
  scratch.clear();
  scratch.shrink_to_fit();
  const size_t stride = 3 * size_t{h.vertex_count};
  std::vector<float> xyz(stride);
  for (uint32_t k = 0; k < h.frame_count; ++k) {
    ASSERT_EQ(msq_decoder_read_frame(dec, k, xyz.data(), xyz.size()), MSQ_OK) << msq_last_error();
    EXPECT_EQ(std::memcmp(xyz.data(), expected.data() + stride * k, stride * sizeof(float)), 0);
  }
  msq_decoder_close(dec);
}

#define EXPECT_FAILS(call, code, text)                                                          \
  do {                                                                                          \
    EXPECT_EQ((call), (code)) << #call;                                                         \
    EXPECT_NE(std::string(msq_last_error()).find(text), std::string::npos) << msq_last_error(); \
  } while (0)

// NULL where an object is needed, wrong sizes, out-of-range indices: an
// error naming the function and the argument, outputs untouched.
TEST(CApi, NullPointersAndWrongSizes) {
  const msq_encode_options o = small_gof_options();
  Encoded e = encode_c(&o);
  const msq_sequence_info info = c_info(e.seq.info);
  uint8_t* data = reinterpret_cast<uint8_t*>(&e);  // a sentinel that must stay
  uint8_t* const sentinel = data;
  size_t size = 7;
  const uint32_t nf = static_cast<uint32_t>(e.faces.size() / 3);
  const float* p = e.seq.positions.data();
  EXPECT_FAILS(msq_encode(nullptr, p, e.faces.data(), nf, &o, &data, &size, nullptr), MSQ_INVALID_ARGUMENT,
               "msq_encode: info is NULL");
  EXPECT_FAILS(msq_encode(&info, nullptr, e.faces.data(), nf, &o, &data, &size, nullptr), MSQ_INVALID_ARGUMENT,
               "positions is NULL");
  EXPECT_FAILS(msq_encode(&info, p, nullptr, nf, &o, &data, &size, nullptr), MSQ_INVALID_ARGUMENT, "faces is NULL");
  EXPECT_FAILS(msq_encode(&info, p, e.faces.data(), nf, &o, nullptr, &size, nullptr), MSQ_INVALID_ARGUMENT, "out_data");
  EXPECT_FAILS(msq_encode(&info, p, e.faces.data(), nf, &o, &data, nullptr, nullptr), MSQ_INVALID_ARGUMENT, "out_size");
  std::vector<uint32_t> bad_faces = e.faces;
  bad_faces[4] = info.vertex_count;
  EXPECT_FAILS(msq_encode(&info, p, bad_faces.data(), nf, &o, &data, &size, nullptr), MSQ_INVALID_ARGUMENT,
               "msq_encode: face 1 references vertex 48 but there are 48 vertices");
  msq_sequence_info empty = info;
  empty.frame_count = 0;
  EXPECT_FAILS(msq_encode(&empty, p, e.faces.data(), nf, &o, &data, &size, nullptr), MSQ_INVALID_ARGUMENT,
               "nothing to encode");
  msq_sequence_info huge = info;
  huge.frame_count = UINT32_MAX;
  huge.vertex_count = UINT32_MAX;
  EXPECT_EQ(msq_encode(&huge, p, nullptr, 0, &o, &data, &size, nullptr), MSQ_INVALID_ARGUMENT);
  std::vector<float> nan_positions = e.seq.positions;
  nan_positions[100] = std::nanf("");
  EXPECT_FAILS(msq_encode(&info, nan_positions.data(), e.faces.data(), nf, &o, &data, &size, nullptr),
               MSQ_INVALID_ARGUMENT, "not finite");
  EXPECT_EQ(data, sentinel);
  EXPECT_EQ(size, 7u);

  msq_decoder* d = reinterpret_cast<msq_decoder*>(sentinel);
  EXPECT_FAILS(msq_decoder_open(nullptr, 10, nullptr, nullptr, &d), MSQ_INVALID_ARGUMENT, "data is NULL");
  EXPECT_FAILS(msq_decoder_open(e.bytes.data(), e.bytes.size(), nullptr, nullptr, nullptr), MSQ_INVALID_ARGUMENT,
               "out is NULL");
  EXPECT_EQ(d, reinterpret_cast<msq_decoder*>(sentinel));
  msq_header h{};
  const float* frames = nullptr;
  uint32_t first = 0, count = 0;
  const uint32_t* faces = nullptr;
  float xyz[3];
  EXPECT_FAILS(msq_decoder_header(nullptr, &h), MSQ_INVALID_ARGUMENT, "decoder is NULL");
  EXPECT_FAILS(msq_decoder_faces(nullptr, &faces, &count), MSQ_INVALID_ARGUMENT, "decoder is NULL");
  EXPECT_FAILS(msq_decoder_decode_gof(nullptr, 0, &frames, &first, &count), MSQ_INVALID_ARGUMENT, "decoder is NULL");
  EXPECT_FAILS(msq_decoder_read_frame(nullptr, 0, xyz, 3), MSQ_INVALID_ARGUMENT, "decoder is NULL");
  msq_decoder_close(nullptr);
  msq_free(nullptr);

  ASSERT_EQ(msq_decoder_open(e.bytes.data(), e.bytes.size(), nullptr, nullptr, &d), MSQ_OK);
  EXPECT_FAILS(msq_decoder_header(d, nullptr), MSQ_INVALID_ARGUMENT, "out is NULL");
  EXPECT_FAILS(msq_decoder_faces(d, nullptr, &count), MSQ_INVALID_ARGUMENT, "NULL");
  EXPECT_FAILS(msq_decoder_decode_gof(d, 0, nullptr, &first, &count), MSQ_INVALID_ARGUMENT, "NULL");
  EXPECT_FAILS(msq_decoder_decode_gof(d, 3, &frames, &first, &count), MSQ_INVALID_ARGUMENT, "GOF 3 of 3");
  EXPECT_FAILS(msq_decoder_read_frame(d, 21, xyz, 3 * 48), MSQ_INVALID_ARGUMENT, "frame 21 of 21");
  EXPECT_FAILS(msq_decoder_read_frame(d, 0, xyz, 3), MSQ_INVALID_ARGUMENT, "xyz holds 3 floats, a frame 144");
  EXPECT_FAILS(msq_decoder_read_frame(d, 0, nullptr, 144), MSQ_INVALID_ARGUMENT, "xyz is NULL");
  EXPECT_EQ(frames, nullptr);
  msq_decoder_close(d);
}

TEST(CApi, InvalidOptions) {
  Encoded e = encode_c(nullptr, 16);
  const msq_sequence_info info = c_info(e.seq.info);
  const uint32_t nf = static_cast<uint32_t>(e.faces.size() / 3);
  auto try_options = [&](auto change, const char* text) {
    msq_encode_options o;
    msq_encode_options_init(&o);
    change(o);
    uint8_t* data = nullptr;
    size_t size = 0;
    EXPECT_FAILS(msq_encode(&info, e.seq.positions.data(), e.faces.data(), nf, &o, &data, &size, nullptr),
                 MSQ_INVALID_ARGUMENT, text);
    EXPECT_EQ(data, nullptr);
  };
  try_options([](msq_encode_options& o) { o.profile = 7; }, "profile 7");
  try_options([](msq_encode_options& o) { o.rate_plan = -1; }, "rate_plan -1");
  try_options(
      [](msq_encode_options& o) {
        o.target_bpvf = 4;
        o.target_kg = 1;
      },
      "cannot be combined");
  try_options([](msq_encode_options& o) { o.target_bpvf = std::nan(""); }, "out of range");
  try_options([](msq_encode_options& o) { o.target_kg = -1; }, "out of range");
  try_options(
      [](msq_encode_options& o) {
        o.gof = 12;
        o.transform = MSQ_TRANSFORM_LIFTING;
      },
      "multiple of 2^levels");
  try_options([](msq_encode_options& o) { o.transform = 3; }, "transform 3");
  try_options([](msq_encode_options& o) { o.window = 300; }, "out of range");
  try_options([](msq_encode_options& o) { o.clusters = 65; }, "out of range");
  try_options([](msq_encode_options& o) { o.levels = 11; }, "out of range");
  try_options([](msq_encode_options& o) { o.quality = 50; }, "out of range");
}

// Empty, truncated and corrupted buffers: a status and a message, never a
// crash (the ASan build runs this too), never a frame that is not finite.
TEST(CApi, DamagedInput) {
  const msq_encode_options o = small_gof_options();
  const Encoded e = encode_c(&o, 12);
  ASSERT_FALSE(e.bytes.empty());
  msq_decoder* d = nullptr;
  const uint8_t none = 0;
  EXPECT_NE(msq_decoder_open(&none, 0, nullptr, "empty.msq", &d), MSQ_OK);
  EXPECT_NE(std::string(msq_last_error()).find("empty.msq"), std::string::npos) << msq_last_error();
  EXPECT_NE(msq_decoder_open(nullptr, 0, nullptr, "null.msq", &d), MSQ_OK);
  EXPECT_EQ(d, nullptr);

  msq_decode_options options;
  msq_decode_options_init(&options);
  options.threads = 1;
  // Every decode of every damaged input: either a clean failure or finite frames.
  auto exercise = [&](const std::vector<uint8_t>& bytes) {
    msq_decoder* dec = nullptr;
    const msq_status s = msq_decoder_open(bytes.data(), bytes.size(), &options, "damaged.msq", &dec);
    if (s != MSQ_OK) {
      EXPECT_EQ(dec, nullptr);
      EXPECT_GT(std::strlen(msq_last_error()), 0u);
      EXPECT_STREQ(msq_status_name(s), status_code_name(static_cast<StatusCode>(s)));
      return;
    }
    msq_header h{};
    EXPECT_EQ(msq_decoder_header(dec, &h), MSQ_OK);
    for (uint32_t g = 0; g < h.gof_count; ++g) {
      const float* p = nullptr;
      uint32_t first = 0, n = 0;
      if (msq_decoder_decode_gof(dec, g, &p, &first, &n) != MSQ_OK) {
        EXPECT_GT(std::strlen(msq_last_error()), 0u);
        continue;
      }
      for (size_t i = 0; i < size_t{n} * h.vertex_count * 3; ++i) ASSERT_TRUE(std::isfinite(p[i]));
    }
    msq_decoder_close(dec);
  };
  for (size_t n = 0; n < e.bytes.size(); n += 1 + n / 16) {
    exercise(std::vector<uint8_t>(e.bytes.begin(), e.bytes.begin() + static_cast<std::ptrdiff_t>(n)));
    EXPECT_NE(msq_decoder_open(e.bytes.data(), n, &options, "cut.msq", &d), MSQ_OK) << n << " bytes";
  }
  for (size_t i = 0; i < e.bytes.size(); i += 3) {
    std::vector<uint8_t> bad = e.bytes;
    bad[i] ^= static_cast<uint8_t>(0x5A + i);
    exercise(bad);
  }
}

TEST(CApi, LimitsAndMessages) {
  const Encoded e = encode_c(nullptr, 16);
  msq_decode_options options;
  msq_decode_options_init(&options);
  EXPECT_EQ(options.max_vertices, DecodeOptions().max_vertices);
  EXPECT_EQ(options.max_gof_bytes, DecodeOptions().max_gof_bytes);
  options.max_vertices = 10;
  msq_decoder* d = nullptr;
  EXPECT_EQ(msq_decoder_open(e.bytes.data(), e.bytes.size(), &options, "big.msq", &d), MSQ_LIMIT_EXCEEDED);
  EXPECT_NE(std::string(msq_last_error()).find("big.msq"), std::string::npos) << msq_last_error();

  // The message is per thread, and a success clears it.
  std::string other;
  std::thread([&] {
    other = msq_last_error();
    ASSERT_EQ(msq_decoder_open(e.bytes.data(), e.bytes.size(), nullptr, nullptr, &d), MSQ_OK);
    msq_decoder_close(d);
  }).join();
  EXPECT_EQ(other, "");
  EXPECT_NE(std::string(msq_last_error()), "");
  msq_header h{};
  EXPECT_EQ(msq_decoder_header(nullptr, &h), MSQ_INVALID_ARGUMENT);
  ASSERT_EQ(msq_decoder_open(e.bytes.data(), e.bytes.size(), nullptr, nullptr, &d), MSQ_OK);
  EXPECT_STREQ(msq_last_error(), "");
  msq_decoder_close(d);

  EXPECT_STREQ(msq_status_name(MSQ_OK), "ok");
  EXPECT_STREQ(msq_status_name(MSQ_CORRUPT), "corrupt");
  EXPECT_STREQ(msq_status_name(42), "unknown");
  EXPECT_STREQ(msq_status_name(-1), "unknown");
  EXPECT_STREQ(msq_version(), MESHSEQ_VERSION_STRING);
}

}  // namespace
}  // namespace meshseq
