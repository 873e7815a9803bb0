// Integer binarizations on top of the binary range coder, each with its own
// adaptive contexts. Encoder and decoder of each live side by side.
//
// UIntModel: adaptive Exp-Golomb. v + 1 is split into a bucket k =
// floor(log2(v + 1)), sent in unary (one context per unary position), and
// k mantissa bits; the first kAdaptiveMantissaBits mantissa bits below the
// leading one have contexts per bucket, the rest are sent raw. Values up to
// 2^32 - 1; the decoder's unary loop is bounded, so corrupt data cannot make
// it spin.
//
// SIntModel: zero flag, sign, then |v| - 1 with a UIntModel.
#pragma once

#include <array>
#include <bit>
#include <cstdint>

#include "meshseq/entropy/range_coder.h"

namespace meshseq::entropy {

class UIntModel {
 public:
  static constexpr int kMaxBucket = 32;
  static constexpr int kAdaptiveMantissaBits = 2;

  void encode(RangeEncoder& enc, uint32_t v) {
    const uint64_t w = uint64_t{v} + 1;
    const int k = std::bit_width(w) - 1;  // 0..32
    for (int i = 0; i < k; ++i) enc.encode(prefix_[i], 1);
    if (k < kMaxBucket) enc.encode(prefix_[k], 0);
    encode_mantissa(enc, k, w - (uint64_t{1} << k));
  }

  // Returns false when the decoded value does not fit 32 bits (corrupt).
  [[gnu::always_inline]] bool decode(RangeDecoder& dec, uint32_t* out) {
    int k = 0;
    while (k < kMaxBucket && dec.decode(prefix_[k])) ++k;
    const uint64_t w = (uint64_t{1} << k) + decode_mantissa(dec, k);
    if (w - 1 > 0xFFFFFFFFull) return false;
    *out = static_cast<uint32_t>(w - 1);
    return true;
  }

 private:
  void encode_mantissa(RangeEncoder& enc, int k, uint64_t m) {
    int adaptive = k < kAdaptiveMantissaBits ? k : kAdaptiveMantissaBits;
    int node = 1;
    for (int i = 0; i < adaptive; ++i) {
      int bit = static_cast<int>((m >> (k - 1 - i)) & 1);
      enc.encode(mantissa_[k][node], bit);
      node = 2 * node + bit;
    }
    int raw = k - adaptive;
    while (raw > 0) {
      int n = raw > 16 ? 16 : raw;
      enc.encode_raw(static_cast<uint32_t>((m >> (raw - n)) & ((1u << n) - 1)), n);
      raw -= n;
    }
  }
  [[gnu::always_inline]] uint64_t decode_mantissa(RangeDecoder& dec, int k) {
    int adaptive = k < kAdaptiveMantissaBits ? k : kAdaptiveMantissaBits;
    int node = 1;
    uint64_t m = 0;
    for (int i = 0; i < adaptive; ++i) {
      int bit = dec.decode(mantissa_[k][node]);
      node = 2 * node + bit;
      m = (m << 1) | static_cast<uint64_t>(bit);
    }
    int raw = k - adaptive;
    while (raw > 0) {
      int n = raw > 16 ? 16 : raw;
      m = (m << n) | dec.decode_raw(n);
      raw -= n;
    }
    return m;
  }

  std::array<BitModel, kMaxBucket + 1> prefix_{};
  std::array<std::array<BitModel, 1 << kAdaptiveMantissaBits>, kMaxBucket + 1> mantissa_{};
};

class SIntModel {
 public:
  void encode(RangeEncoder& enc, int32_t v) {
    enc.encode(zero_, v != 0);
    if (v == 0) return;
    enc.encode(sign_, v < 0);
    const uint32_t mag = v < 0 ? static_cast<uint32_t>(-(int64_t{v})) : static_cast<uint32_t>(v);
    magnitude_.encode(enc, mag - 1);
  }
  // Returns false when the value does not fit int32 (corrupt).
  bool decode(RangeDecoder& dec, int32_t* out) {
    if (!dec.decode(zero_)) {
      *out = 0;
      return true;
    }
    const bool negative = dec.decode(sign_);
    uint32_t m1 = 0;
    if (!magnitude_.decode(dec, &m1)) return false;
    const int64_t mag = int64_t{m1} + 1;
    const int64_t v = negative ? -mag : mag;
    if (v > INT32_MAX || v < INT32_MIN) return false;
    *out = static_cast<int32_t>(v);
    return true;
  }

 private:
  BitModel zero_, sign_;
  UIntModel magnitude_;
};

// A symbol of `Bits` bits coded MSB first down a binary tree of contexts
// (2^Bits - 1 contexts): the right coder for small alphabets (valences,
// cluster labels, op codes).
template <int Bits>
class TreeModel {
 public:
  static constexpr uint32_t kSymbols = 1u << Bits;
  void encode(RangeEncoder& enc, uint32_t symbol) {
    uint32_t node = 1;
    for (int i = Bits - 1; i >= 0; --i) {
      int bit = static_cast<int>((symbol >> i) & 1);
      enc.encode(nodes_[node], bit);
      node = 2 * node + static_cast<uint32_t>(bit);
    }
  }
  uint32_t decode(RangeDecoder& dec) {
    uint32_t node = 1;
    for (int i = 0; i < Bits; ++i) node = 2 * node + static_cast<uint32_t>(dec.decode(nodes_[node]));
    return node - kSymbols;
  }

 private:
  std::array<BitModel, kSymbols> nodes_{};
};

}  // namespace meshseq::entropy
