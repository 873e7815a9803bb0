#include "meshseq/codec/coefficient_coder.h"

#include <array>
#include <cstdlib>
#include <memory>

#include "meshseq/entropy/integer_coder.h"

namespace meshseq::codec {
namespace {

using entropy::BitModel;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::UIntModel;

inline uint32_t magnitude(int32_t v) { return static_cast<uint32_t>(std::abs(v)); }

// The two sides of one traversal: code() writes (encoder) or reads (decoder)
// a signed value as zero flag, sign, magnitude - 1.
struct Encoding {
  static constexpr bool kDecoding = false;
  RangeEncoder enc;
  [[gnu::always_inline]] bool code(BitModel& zero, BitModel& sign, UIntModel& mag, int32_t& v) {
    enc.encode(zero, v != 0);
    if (v != 0) {
      enc.encode(sign, v < 0);
      mag.encode(enc, magnitude(v) - 1);
    }
    return true;
  }
};

struct Decoding {
  static constexpr bool kDecoding = true;
  RangeDecoder dec;
  [[gnu::always_inline]] bool code(BitModel& zero, BitModel& sign, UIntModel& mag, int32_t& v) {
    if (!dec.decode(zero)) {
      v = 0;
      return true;
    }
    const bool negative = dec.decode(sign);
    uint32_t m1 = 0;
    if (!mag.decode(dec, &m1) || m1 >= static_cast<uint32_t>(kMaxQuantized)) return false;
    const int32_t m = static_cast<int32_t>(m1) + 1;
    v = negative ? -m : m;
    return true;
  }
};

// --- HF ---------------------------------------------------------------------

constexpr int kHfBuckets = 7;

inline int hf_bucket(uint32_t s) {
  // s = 2a + 2b + d
  if (s < 3) return static_cast<int>(s);  // 0, 1, 2
  if (s < 5) return 3;
  if (s < 8) return 4;
  if (s < 13) return 5;
  return 6;
}

struct HfContexts {
  std::array<std::array<BitModel, kHfBuckets>, 3> zero{};
  std::array<std::array<BitModel, 3>, 3> sign{};
  std::array<std::array<UIntModel, 4>, 3> mag{};
};

template <typename Coder>
bool traverse_hf(Coder& coder, int32_t* q, size_t stride, const std::vector<HfFrame>& frames,
                 std::span<const uint32_t> order) {
  auto ctx = std::make_unique<HfContexts>();
  const int32_t* prev_frame = nullptr;
  for (const HfFrame& f : frames) {
    int32_t* cur = q + size_t{f.t} * stride;
    uint32_t a_prev[3] = {0, 0, 0};
    for (uint32_t i : order) {
      int32_t* v = cur + 3 * size_t{i};
      uint32_t d = 0;
      for (int axis = 0; axis < 3; ++axis) {
        int32_t b_val = prev_frame ? prev_frame[3 * size_t{i} + axis] : 0;
        const uint32_t s = 2 * a_prev[axis] + 2 * magnitude(b_val) + d;
        const int bucket = hf_bucket(s);
        const int sign_ctx = b_val == 0 ? 0 : (b_val > 0 ? 1 : 2);
        if (!coder.code(ctx->zero[axis][bucket], ctx->sign[axis][sign_ctx],
                        ctx->mag[axis][bucket >> 1], v[axis])) {
          return false;
        }
        const uint32_t m = magnitude(v[axis]);
        a_prev[axis] = m > 64 ? 64 : m;
        d = a_prev[axis];
      }
    }
    prev_frame = cur;
  }
  return true;
}

// --- LF ---------------------------------------------------------------------

constexpr int kLfBuckets = 5;

inline int lf_bucket(uint32_t m) {
  if (m == 0) return 0;
  if (m < 3) return 1;
  if (m < 7) return 2;
  if (m < 15) return 3;
  return 4;
}

struct LfContexts {
  std::array<std::array<BitModel, kLfBuckets>, 3> zero{};
  std::array<std::array<BitModel, kLfBuckets>, 3> sign{};
  std::array<std::array<UIntModel, kLfBuckets>, 3> mag{};
};

template <typename Coder>
bool traverse_lf(Coder& coder, int32_t* q, size_t stride, std::span<const uint32_t> lf_frames,
                 std::span<const uint32_t> order) {
  auto ctx = std::make_unique<LfContexts>();
  for (uint32_t t : lf_frames) {
    int32_t* cur = q + size_t{t} * stride;
    int32_t previous[3] = {0, 0, 0};
    uint32_t previous_diff[3] = {0, 0, 0};
    for (uint32_t i : order) {
      int32_t* v = cur + 3 * size_t{i};
      for (int axis = 0; axis < 3; ++axis) {
        const int bucket = lf_bucket(previous_diff[axis]);
        // Differences of values within +-kMaxQuantized fit in int32.
        int32_t diff = v[axis] - previous[axis];
        if (!coder.code(ctx->zero[axis][bucket], ctx->sign[axis][bucket], ctx->mag[axis][bucket],
                        diff)) {
          return false;
        }
        const int64_t value = int64_t{previous[axis]} + diff;
        if (value > kMaxQuantized || value < -kMaxQuantized) return false;
        if constexpr (Coder::kDecoding) v[axis] = static_cast<int32_t>(value);
        previous[axis] = static_cast<int32_t>(value);
        previous_diff[axis] = magnitude(diff);
      }
    }
  }
  return true;
}

}  // namespace

std::vector<uint8_t> encode_hf_level(std::span<const int32_t> q, size_t stride,
                                     const std::vector<HfFrame>& frames,
                                     std::span<const uint32_t> order) {
  Encoding e;
  // The traversal only reads the values on the encoder side.
  traverse_hf(e, const_cast<int32_t*>(q.data()), stride, frames, order);
  return e.enc.finish();
}

bool decode_hf_level(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                     const std::vector<HfFrame>& frames, std::span<const uint32_t> order) {
  Decoding d{RangeDecoder(bytes)};
  if (!traverse_hf(d, q.data(), stride, frames, order)) return false;
  return d.dec.finished_exactly();
}

std::vector<uint8_t> encode_lf_frames(std::span<const int32_t> q, size_t stride,
                                      std::span<const uint32_t> lf_frames,
                                      std::span<const uint32_t> order) {
  Encoding e;
  traverse_lf(e, const_cast<int32_t*>(q.data()), stride, lf_frames, order);
  return e.enc.finish();
}

bool decode_lf_frames(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                      std::span<const uint32_t> lf_frames, std::span<const uint32_t> order) {
  Decoding d{RangeDecoder(bytes)};
  if (!traverse_lf(d, q.data(), stride, lf_frames, order)) return false;
  return d.dec.finished_exactly();
}

}  // namespace meshseq::codec
