#include "meshseq/codec/paper_coefficient_coder.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdlib>
#include <memory>

#include "meshseq/codec/stream_fault.h"
#include "meshseq/core/target_clones.h"
#include "meshseq/entropy/integer_coder.h"

namespace meshseq::codec {
namespace {

using entropy::BitModel;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::SymbolModel;
using entropy::UIntModel;

inline uint32_t magnitude(int32_t v) { return static_cast<uint32_t>(std::abs(v)); }

// Magnitudes as tokens of an N-symbol model (see the header): 0 .. kDirect-1
// are tokens of their own; above, two tokens per octave (the bit below the
// leading one picks the half) followed by the bits under it, raw; the last
// token is an escape to an adaptive Exp-Golomb code of m - kEscapeBase.
template <int N, int kDirectBits, uint32_t kMaxMagnitudeValue>
struct MagnitudeTokens {
  static constexpr int kSymbols = N;
  // Larger magnitudes are corrupt data.
  static constexpr uint32_t kMaxMagnitude = kMaxMagnitudeValue;
  static constexpr uint32_t kDirect = 1u << kDirectBits;
  static constexpr int kEscape = N - 1;
  // The first magnitude whose token would reach the escape.
  static constexpr int kEscapeOctave = kDirectBits + (kEscape - static_cast<int>(kDirect)) / 2;
  static constexpr uint32_t kEscapeBase = (2u + static_cast<uint32_t>((kEscape - static_cast<int>(kDirect)) & 1))
                                          << (kEscapeOctave - 1);
  static_assert(N >= 4 && kDirectBits >= 1 && kEscapeOctave - 1 <= 16);

  // Token of m and, for tokens with raw bits, their count and value.
  [[gnu::always_inline]] static int token(uint32_t m, int* raw_bits, uint32_t* raw) {
    *raw_bits = 0;
    if (m < kDirect) return static_cast<int>(m);
    if (m >= kEscapeBase) return kEscape;
    const int n = std::bit_width(m) - 1;  // >= kDirectBits
    const uint32_t half = (m >> (n - 1)) & 1;
    *raw_bits = n - 1;
    *raw = m & ((1u << (n - 1)) - 1);
    return static_cast<int>(kDirect) + 2 * (n - kDirectBits) + static_cast<int>(half);
  }
  // For a token between the direct ones and the escape: its smallest
  // magnitude and raw bit count.
  [[gnu::always_inline]] static uint32_t base(int t, int* raw_bits) {
    const int k = t - static_cast<int>(kDirect);
    const int n = kDirectBits + k / 2;
    *raw_bits = n - 1;
    return (2u + static_cast<uint32_t>(k & 1)) << (n - 1);
  }
};

// The two sides of one traversal: code() writes (encoder) or reads (decoder)
// a signed value as a magnitude token (and its raw bits or escape) then, when
// nonzero, a sign.
struct Encoding {
  static constexpr bool kDecoding = false, kDiagnosing = false;
  RangeEncoder enc;
  template <typename Tokens, typename Model>
  [[gnu::always_inline]] bool code(Model& mag, UIntModel& escape, BitModel& sign, int32_t& v, uint32_t* magnitude_out) {
    const uint32_t m = magnitude(v);
    *magnitude_out = m;
    int raw_bits = 0;
    uint32_t raw = 0;
    const int t = Tokens::token(m, &raw_bits, &raw);
    enc.encode(mag, t);
    if (t == Tokens::kEscape) {
      escape.encode(enc, m - Tokens::kEscapeBase);
    } else if (raw_bits > 0) {
      enc.encode_bits(raw, raw_bits);
    }
    if (m != 0) enc.encode(sign, v < 0);
    return true;
  }
};

struct Decoding {
  static constexpr bool kDecoding = true, kDiagnosing = false;
  RangeDecoder dec;
  template <typename Tokens, typename Model>
  [[gnu::always_inline]] bool code(Model& mag, UIntModel& escape, BitModel& sign, int32_t& v, uint32_t* magnitude_out) {
    const int t = dec.decode(mag);
    uint32_t m;
    if (t < static_cast<int>(Tokens::kDirect)) {
      m = static_cast<uint32_t>(t);
      if (m == 0) {
        v = 0;
        *magnitude_out = 0;
        return true;
      }
    } else if (t < Tokens::kEscape) {
      int raw_bits = 0;
      m = Tokens::base(t, &raw_bits);
      if (raw_bits > 0) m += dec.decode_bits(raw_bits);
    } else {
      uint32_t e = 0;
      if (!escape.decode(dec, &e) || e > Tokens::kMaxMagnitude - Tokens::kEscapeBase) return false;
      m = e + Tokens::kEscapeBase;
    }
    const int32_t value = static_cast<int32_t>(m);
    v = dec.decode(sign) ? -value : value;
    *magnitude_out = m;
    return true;
  }
};

// The decoder diagnosing a stream that failed (stream_fault.h).
struct Diagnosing : Decoding {
  static constexpr bool kDiagnosing = true;
  StreamFault fault;
};

// --- HF ---------------------------------------------------------------------

// What fails when a magnitude's escape code does not decode or exceeds
// the token's limit.
constexpr const char* kBadEscape = "a magnitude beyond its limit";

using HfTokens = MagnitudeTokens<16, 3, kMaxQuantized>;
constexpr int kHfBuckets = 9;

// The bucket of s = 2a + 2b + d (each of a, b, d at most 64), by table: the
// bucket is what branch prediction cannot guess.
constexpr uint32_t kHfMaxSum = 5 * 64;
constexpr int hf_bucket_of(uint32_t s) {
  if (s < 3) return static_cast<int>(s);  // 0, 1, 2
  if (s < 5) return 3;
  if (s < 8) return 4;
  if (s < 13) return 5;
  if (s < 24) return 6;
  if (s < 48) return 7;
  return 8;
}
constexpr auto kHfBucket = [] {
  std::array<uint8_t, kHfMaxSum + 1> t{};
  for (uint32_t s = 0; s <= kHfMaxSum; ++s) t[s] = static_cast<uint8_t>(hf_bucket_of(s));
  return t;
}();
inline int hf_bucket(uint32_t s) { return kHfBucket[s]; }

struct HfContexts {
  std::array<std::array<SymbolModel<HfTokens::kSymbols>, kHfBuckets>, 3> mag{};
  std::array<UIntModel, 3> escape{};
  std::array<std::array<BitModel, 3>, 3> sign{};
};

// Inlined into each caller, so that the decoder's clones (MESHSEQ_HOT_CLONES)
// compile the whole traversal for their target.
template <typename Coder>
[[gnu::always_inline]] inline bool traverse_hf(Coder& coder, int32_t* q, size_t stride,
                                               const std::vector<HfFrame>& frames, std::span<const uint32_t> order) {
  auto ctx = std::make_unique<HfContexts>();
  // What the contexts take from the level's previous frame, per value, in
  // one pass over that frame: 2 min(|b|, 64) in bits 0-7, the sign context
  // in bits 8-9 (all zero before the first frame).
  std::vector<uint16_t> before(frames.empty() ? 0 : stride, 0);
  const int32_t* prev_frame = nullptr;
  for (const HfFrame& f : frames) {
    int32_t* cur = q + size_t{f.t} * stride;
    if (prev_frame) {
      for (size_t j = 0; j < stride; ++j) {
        const int32_t b = prev_frame[j];
        const uint32_t m = magnitude(b);
        const uint32_t sign_ctx = static_cast<uint32_t>(b > 0) | static_cast<uint32_t>(b < 0) << 1;  // 0, 1 (+), 2 (-)
        before[j] = static_cast<uint16_t>(2 * (m > 64 ? 64 : m) | sign_ctx << 8);
      }
    }
    uint32_t a2[3] = {0, 0, 0};  // 2a per axis
    for (uint32_t i : order) {
      int32_t* v = cur + 3 * size_t{i};
      const uint16_t* b = before.data() + 3 * size_t{i};
      uint32_t d = 0;
      for (int axis = 0; axis < 3; ++axis) {
        const uint32_t c = b[axis];
        const int bucket = hf_bucket(a2[axis] + (c & 0xFF) + d);
        uint32_t m = 0;
        if (!coder.template code<HfTokens>(ctx->mag[axis][bucket], ctx->escape[axis], ctx->sign[axis][c >> 8], v[axis],
                                           &m)) {
          return fail(coder, [&] { return StreamFault{kBadEscape, &f - frames.data(), i, axis}; });
        }
        d = m > 64 ? 64 : m;
        a2[axis] = 2 * d;
      }
    }
    prev_frame = cur;
  }
  return true;
}

// --- LF ---------------------------------------------------------------------

// Differences of two values within +-kMaxQuantized.
using LfTokens = MagnitudeTokens<32, 1, 2 * uint32_t{kMaxQuantized}>;
constexpr int kLfBuckets = 12;

// The octave of the previous difference's magnitude.
inline int lf_bucket(uint32_t m) {
  const int octave = std::bit_width(m);
  return octave < kLfBuckets - 1 ? octave : kLfBuckets - 1;
}

struct LfContexts {
  std::array<std::array<SymbolModel<LfTokens::kSymbols>, kLfBuckets>, 3> mag{};
  std::array<UIntModel, 3> escape{};
  std::array<std::array<BitModel, kLfBuckets>, 3> sign{};
};

// The index of LF frame t in the stream (for a fault).
int64_t index_of(std::span<const uint32_t> lf_frames, uint32_t t) {
  return std::find(lf_frames.begin(), lf_frames.end(), t) - lf_frames.begin();
}

template <typename Coder>
[[gnu::always_inline]] inline bool traverse_lf(Coder& coder, int32_t* q, size_t stride,
                                               std::span<const uint32_t> lf_frames, std::span<const uint32_t> order) {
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
        uint32_t m = 0;
        if (!coder.template code<LfTokens>(ctx->mag[axis][bucket], ctx->escape[axis], ctx->sign[axis][bucket], diff,
                                           &m)) {
          return fail(coder, [&] { return StreamFault{kBadEscape, index_of(lf_frames, t), i, axis}; });
        }
        const int64_t value = int64_t{previous[axis]} + diff;
        if (value > kMaxQuantized || value < -kMaxQuantized) {
          return fail(coder, [&] { return StreamFault{"a value beyond +-2^28", index_of(lf_frames, t), i, axis}; });
        }
        if constexpr (Coder::kDecoding) v[axis] = static_cast<int32_t>(value);
        previous[axis] = static_cast<int32_t>(value);
        previous_diff[axis] = m;
      }
    }
  }
  return true;
}

}  // namespace

std::vector<uint8_t> encode_hf_level(std::span<const int32_t> q, size_t stride, const std::vector<HfFrame>& frames,
                                     std::span<const uint32_t> order) {
  Encoding e;
  // The traversal only reads the values on the encoder side.
  traverse_hf(e, const_cast<int32_t*>(q.data()), stride, frames, order);
  return e.enc.finish();
}

MESHSEQ_HOT_CLONES
bool decode_hf_level(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                     const std::vector<HfFrame>& frames, std::span<const uint32_t> order) {
  Decoding d{RangeDecoder(bytes)};
  if (!traverse_hf(d, q.data(), stride, frames, order)) return false;
  return d.dec.finished_exactly();
}

StreamFault diagnose_hf_level(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                              const std::vector<HfFrame>& frames, std::span<const uint32_t> order) {
  Diagnosing d{{RangeDecoder(bytes)}, {}};
  if (!traverse_hf(d, q.data(), stride, frames, order)) return d.fault;
  return end_fault(d.dec, bytes.size());
}

std::vector<uint8_t> encode_lf_frames(std::span<const int32_t> q, size_t stride, std::span<const uint32_t> lf_frames,
                                      std::span<const uint32_t> order) {
  Encoding e;
  traverse_lf(e, const_cast<int32_t*>(q.data()), stride, lf_frames, order);
  return e.enc.finish();
}

MESHSEQ_HOT_CLONES
bool decode_lf_frames(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                      std::span<const uint32_t> lf_frames, std::span<const uint32_t> order) {
  Decoding d{RangeDecoder(bytes)};
  if (!traverse_lf(d, q.data(), stride, lf_frames, order)) return false;
  return d.dec.finished_exactly();
}

StreamFault diagnose_lf_frames(std::span<const uint8_t> bytes, std::span<int32_t> q, size_t stride,
                               std::span<const uint32_t> lf_frames, std::span<const uint32_t> order) {
  Diagnosing d{{RangeDecoder(bytes)}, {}};
  if (!traverse_lf(d, q.data(), stride, lf_frames, order)) return d.fault;
  return end_fault(d.dec, bytes.size());
}

}  // namespace meshseq::codec
