// Adaptive binary range coder: the entropy coder under everything meshseq
// writes (coefficients, displacement vectors, connectivity symbols).
//
// The arithmetic is that of the LZMA range coder (32-bit range, carry
// propagated through a cached byte). Probabilities are kept with 22 bits of
// precision and applied with a 32x32->64 multiply, so that very skewed
// contexts (zero flags at low rates, p(1) near 0.001) are not held back by a
// probability floor. The adaptation rate starts fast and slows down as a
// context sees more symbols (1/4, 1/8, ... down to 1/128), which approximates
// a frequency count for the many small contexts of a mesh coder and then
// tracks drift (entropy_test bounds its cost against the entropy;
// docs/DECISIONS.md "The range coder").
//
// Contract of the decoder (safe for untrusted input): it never reads outside
// its span; past the end it reads zero bytes and counts them, so a hot loop
// needs no bounds check, and the caller checks overrun() at a checkpoint.
// A well-formed stream is consumed exactly: after the last symbol,
// position() == size() and overrun() == false (see finished_exactly()).
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

namespace meshseq::entropy {

inline constexpr int kProbBits = 22;
inline constexpr uint32_t kProbOne = 1u << kProbBits;
inline constexpr int kMaxAdaptShift = 7;
inline constexpr uint32_t kTopValue = 1u << 24;

namespace detail {
constexpr std::array<uint8_t, 129> make_shift_table() {
  std::array<uint8_t, 129> t{};
  for (uint32_t seen = 0; seen <= 128; ++seen) {
    int shift = 2;
    while ((1u << shift) < seen + 2 && shift < kMaxAdaptShift) ++shift;
    t[seen] = static_cast<uint8_t>(shift);
  }
  return t;
}
// The adaptation shift of a context that has seen `seen` symbols, counting
// this one: ceil(log2(seen + 2)) clamped to [2, kMaxAdaptShift].
[[gnu::always_inline]] inline int next_adapt_shift(uint32_t& seen) {
  static constexpr auto kShiftForSeen = make_shift_table();
  // `seen` stops at 128, whose entry is kMaxAdaptShift (no compare here).
  const int shift = kShiftForSeen[seen];
  seen += seen < 128;
  return shift;
}
}  // namespace detail

// One adaptive binary context: the probability that the next bit is 0.
struct BitModel {
  uint32_t p0 = kProbOne / 2;
  uint32_t seen = 0;

  [[gnu::always_inline]] void update(int bit) {
    const int shift = detail::next_adapt_shift(seen);
    // Both moves computed, one kept by a mask: no branch on the
    // (unpredictable) bit, which compilers make of a conditional here.
    const uint32_t down = p0 >> shift, up = (kProbOne - p0) >> shift;
    p0 = p0 + up - ((up + down) & (0u - static_cast<uint32_t>(bit != 0)));
  }
  // Estimated cost in 1/256 bits of coding `bit` now (for encoder decisions).
  uint32_t cost(int bit) const;
};

// One adaptive context over an alphabet of N symbols (a multi-symbol model:
// one range-coder step per symbol instead of a chain of binary decisions).
// cdf[i] = 2^15 x P(symbol < i) for i = 0..N-1 (cdf[0] = 0); it moves
// towards each coded symbol by 1/2^shift of the distance, the shift growing
// with the symbols seen as for BitModel (1/4, 1/8, ... 1/2^kMaxAdaptShift).
// The coder gives every symbol at least 2^-kSymbolFloorBits of the range
// whatever the cdf says, so no symbol is ever impossible (with N <= 32 the
// floors take at most 1/1024 of the range). Decoding searches the edges
// upwards from symbol 0 for N <= 16 (the small symbols are the frequent
// ones), by a branch-free binary search for larger N (docs/DECISIONS.md
// "Decoder speed" has the alternatives measured).
inline constexpr int kSymbolProbBits = 15;
inline constexpr uint32_t kSymbolProbOne = 1u << kSymbolProbBits;
inline constexpr int kSymbolFloorBits = 15;

template <int N>
struct SymbolModel {
  static_assert(N >= 8 && N <= 32 && (N & (N - 1)) == 0, "N: a power of two, 8..32");
  static constexpr int kSymbols = N;
  alignas(64) std::array<uint16_t, N> cdf;
  uint32_t seen = 0;

  constexpr SymbolModel() : cdf() {
    for (int i = 0; i < N; ++i) cdf[i] = static_cast<uint16_t>(i * (kSymbolProbOne / N));
  }
  [[gnu::always_inline]] void update(int symbol) {
    const int shift = detail::next_adapt_shift(seen);
    // Every entry with one formula, 8 at a time (GCC / Clang vector
    // extensions; plain SSE2 or WASM code): those above the symbol rise
    // towards 1, the others fall towards 0, both rounded away from c so that
    // an entry can reach 0 or 1 (a symbol seen nearly always then costs
    // nearly nothing; the coder's floor keeps the others codable). All
    // intermediate values stay below 2^16.
    using Lanes = uint16_t __attribute__((vector_size(16)));
    using Mask = int16_t __attribute__((vector_size(16)));
    constexpr int kLanes = 8;
    const uint16_t round = static_cast<uint16_t>((1u << shift) - 1);
    const Lanes one = Lanes{} + static_cast<uint16_t>(kSymbolProbOne);
    const Mask sym = Mask{} + static_cast<int16_t>(symbol);
    for (int base = 0; base < N; base += kLanes) {
      Lanes c;
      std::memcpy(&c, &cdf[base], sizeof c);
      const Lanes up = c + ((one - c + round) >> shift);
      const Lanes down = c - ((c + round) >> shift);
      const Mask index = Mask{0, 1, 2, 3, 4, 5, 6, 7} + static_cast<int16_t>(base);
      const Lanes rise = reinterpret_cast<Lanes>(index > sym);
      c = (up & rise) | (down & ~rise);
      std::memcpy(&cdf[base], &c, sizeof c);
    }
  }
};

namespace detail {
// The interval of symbol s in a range of `range`: [edge(s), edge(s + 1)),
// edge(i) = r cdf[i] + i floor, edge(N) = range.
struct SymbolSplit {
  uint32_t r, floor;
  template <int N>
  [[gnu::always_inline]] static SymbolSplit of(uint32_t range) {
    const uint32_t floor = range >> kSymbolFloorBits;
    return {(range - N * floor) >> kSymbolProbBits, floor};
  }
  template <int N>
  [[gnu::always_inline]] uint32_t edge(const SymbolModel<N>& m, int i) const {
    return r * m.cdf[i] + static_cast<uint32_t>(i) * floor;
  }
};
}  // namespace detail

class RangeEncoder {
 public:
  RangeEncoder() { bytes_.reserve(1024); }

  void encode(BitModel& m, int bit) {
    const uint32_t bound = static_cast<uint32_t>((uint64_t{range_} * m.p0) >> kProbBits);
    if (bit) {
      low_ += bound;
      range_ -= bound;
    } else {
      range_ = bound;
    }
    m.update(bit);
    normalize();
  }
  // One symbol of a multi-symbol model.
  template <int N>
  void encode(SymbolModel<N>& m, int symbol) {
    const auto split = detail::SymbolSplit::of<N>(range_);
    const uint32_t lo = symbol == 0 ? 0 : split.edge(m, symbol);
    const uint32_t hi = symbol == N - 1 ? range_ : split.edge(m, symbol + 1);
    low_ += lo;
    range_ = hi - lo;
    m.update(symbol);
    normalize();
  }
  // n equiprobable bits (n <= 16) in one step; the decoder divides once.
  void encode_bits(uint32_t value, int n) {
    range_ >>= n;
    low_ += uint64_t{value} * range_;
    normalize();
  }
  // Equiprobable bits, most significant first (nbits <= 24 per call).
  void encode_raw(uint32_t value, int nbits) {
    for (int i = nbits - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((value >> i) & 1) low_ += range_;
      normalize();
    }
  }

  // Flushes and returns the stream; the encoder is spent afterwards.
  std::vector<uint8_t> finish() {
    for (int i = 0; i < 5; ++i) shift_low();
    return std::move(bytes_);
  }
  // Bytes the stream will hold if finished now (for rate accounting).
  size_t size_estimate() const { return bytes_.size() + cache_size_ + 4; }

 private:
  // Keeps the range above 2^24, a byte at a time.
  [[gnu::always_inline]] void normalize() {
    while (range_ < kTopValue) {
      range_ <<= 8;
      shift_low();
    }
  }
  void shift_low() {
    if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const uint8_t carry = static_cast<uint8_t>(low_ >> 32);
      uint8_t temp = cache_;
      do {
        bytes_.push_back(static_cast<uint8_t>(temp + carry));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = static_cast<uint8_t>(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }

  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  std::vector<uint8_t> bytes_;
};

class RangeDecoder {
 public:
  RangeDecoder() = default;
  explicit RangeDecoder(std::span<const uint8_t> data) : data_(data) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | next_byte();
  }

  [[gnu::always_inline]] int decode(BitModel& m) {
    const uint32_t bound = static_cast<uint32_t>((uint64_t{range_} * m.p0) >> kProbBits);
    // Branch-free: the decoded bit is what branch prediction cannot guess.
    const int bit = code_ >= bound;
    const uint32_t mask = 0u - static_cast<uint32_t>(bit);
    code_ -= bound & mask;
    // bit ? range - bound : bound, as arithmetic (compilers turn the
    // conditional into a branch).
    range_ = bound + ((range_ - 2 * bound) & mask);
    m.update(bit);
    normalize();
    return bit;
  }
  // One symbol of a multi-symbol model: the last edge at or below the code.
  template <int N>
  [[gnu::always_inline]] int decode(SymbolModel<N>& m) {
    const auto split = detail::SymbolSplit::of<N>(range_);
    int s = 0;
    uint32_t lo = 0, hi = range_;
    if constexpr (N <= 16) {
      // Upwards from 0: the small symbols are the frequent ones, and each
      // edge is computed without waiting for the previous comparison.
      for (; s < N - 1; ++s) {
        const uint32_t e = split.edge(m, s + 1);
        if (code_ < e) {
          hi = e;
          break;
        }
        lo = e;
      }
    } else {
      // Larger alphabets (LF tokens, whose typical symbol is far from 0):
      // a branch-free binary search.
      for (int step = N / 2; step >= 1; step /= 2) {
        const int t = s + step;
        s = code_ >= split.edge(m, t) ? t : s;
      }
      lo = s == 0 ? 0 : split.edge(m, s);
      hi = s == N - 1 ? range_ : split.edge(m, s + 1);
    }
    code_ -= lo;
    range_ = hi - lo;
    m.update(s);
    normalize();
    return s;
  }
  // The n bits of encode_bits (n <= 16). Corrupt data can make the quotient
  // exceed n bits; it is clamped (the stream is wrong either way, and the
  // caller's exact-consumption check or value bounds report it).
  [[gnu::always_inline]] uint32_t decode_bits(int n) {
    range_ >>= n;
    uint32_t v = code_ / range_;
    const uint32_t max = (1u << n) - 1;
    v = v > max ? max : v;
    code_ -= v * range_;
    normalize();
    return v;
  }
  uint32_t decode_raw(int nbits) {
    uint32_t v = 0;
    for (int i = 0; i < nbits; ++i) {
      range_ >>= 1;
      uint32_t bit = code_ >= range_ ? 1u : 0u;
      if (bit) code_ -= range_;
      v = (v << 1) | bit;
      normalize();
    }
    return v;
  }

  // True when the decoder has read past the end of its data (the stream is
  // truncated or corrupt).
  bool overrun() const { return overrun_ != 0; }
  size_t position() const { return pos_; }
  size_t size() const { return data_.size(); }
  // True for a stream consumed exactly to its last byte.
  bool finished_exactly() const { return !overrun() && pos_ == data_.size(); }

 private:
  [[gnu::always_inline]] void normalize() {
    // The bytes needed to bring the range back above 2^24 (0 to 3; the range
    // is never 0, every interval being at least 2^8 wide), read in one step
    // without a branch on the (unpredictable) count while 4 bytes remain;
    // byte by byte near the end.
    const int n = __builtin_clz(range_) >> 3;
    if (pos_ + 4 <= data_.size()) [[likely]] {
      uint32_t w;
      std::memcpy(&w, data_.data() + pos_, 4);
      if constexpr (std::endian::native == std::endian::little) w = __builtin_bswap32(w);
      code_ = static_cast<uint32_t>((uint64_t{code_} << 32 | w) >> (32 - 8 * n));
      range_ <<= 8 * n;
      pos_ += static_cast<size_t>(n);
      return;
    }
    while (range_ < kTopValue) {
      range_ <<= 8;
      code_ = (code_ << 8) | next_byte();
    }
  }
  uint8_t next_byte() {
    if (pos_ < data_.size()) return data_[pos_++];
    if (overrun_ < 0xFFFFFFFFu) ++overrun_;
    return 0;
  }

  std::span<const uint8_t> data_;
  size_t pos_ = 0;
  uint32_t overrun_ = 0;
  uint32_t code_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
};

}  // namespace meshseq::entropy
