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
// tracks drift. Measured (entropy_test): within 2% of the entropy for
// p(1) >= 0.03, 5% at 0.01, 32% at 0.001.
//
// Contract of the decoder (safe for untrusted input): it never reads outside
// its span; past the end it reads zero bytes and counts them, so a hot loop
// needs no bounds check, and the caller checks overrun() at a checkpoint.
// A well-formed stream is consumed exactly: after the last symbol,
// position() == size() and overrun() == false (see finished_exactly()).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace meshseq::entropy {

inline constexpr int kProbBits = 22;
inline constexpr uint32_t kProbOne = 1u << kProbBits;
inline constexpr int kMaxAdaptShift = 7;
inline constexpr uint32_t kTopValue = 1u << 24;

namespace detail {
constexpr std::array<uint8_t, 128> make_shift_table() {
  std::array<uint8_t, 128> t{};
  for (uint32_t seen = 0; seen < 128; ++seen) {
    int shift = 2;
    while ((1u << shift) < seen + 2 && shift < kMaxAdaptShift) ++shift;
    t[seen] = static_cast<uint8_t>(shift);
  }
  return t;
}
}  // namespace detail

// One adaptive binary context: the probability that the next bit is 0.
struct BitModel {
  uint32_t p0 = kProbOne / 2;
  uint32_t seen = 0;

  // shift = ceil(log2(seen + 2)) clamped to [2, kMaxAdaptShift].
  [[gnu::always_inline]] void update(int bit) {
    static constexpr auto kShiftForSeen = detail::make_shift_table();
    const int shift = seen < 128 ? kShiftForSeen[seen] : kMaxAdaptShift;
    seen += seen < 128;
    // Both moves computed, one kept: no branch on the (unpredictable) bit.
    const uint32_t down = p0 >> shift, up = (kProbOne - p0) >> shift;
    p0 = bit ? p0 - down : p0 + up;
  }
  // Estimated cost in 1/256 bits of coding `bit` now (for encoder decisions).
  uint32_t cost(int bit) const;
};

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
    while (range_ < kTopValue) {
      range_ <<= 8;
      shift_low();
    }
  }
  // Equiprobable bits, most significant first (nbits <= 24 per call).
  void encode_raw(uint32_t value, int nbits) {
    for (int i = nbits - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((value >> i) & 1) low_ += range_;
      while (range_ < kTopValue) {
        range_ <<= 8;
        shift_low();
      }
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
    code_ -= bound & (0u - static_cast<uint32_t>(bit));
    range_ = bit ? range_ - bound : bound;
    m.update(bit);
    while (range_ < kTopValue) {
      range_ <<= 8;
      code_ = (code_ << 8) | next_byte();
    }
    return bit;
  }
  uint32_t decode_raw(int nbits) {
    uint32_t v = 0;
    for (int i = 0; i < nbits; ++i) {
      range_ >>= 1;
      uint32_t bit = code_ >= range_ ? 1u : 0u;
      if (bit) code_ -= range_;
      v = (v << 1) | bit;
      while (range_ < kTopValue) {
        range_ <<= 8;
        code_ = (code_ << 8) | next_byte();
      }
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
