#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "meshseq/entropy/integer_coder.h"
#include "meshseq/entropy/range_coder.h"

namespace meshseq::entropy {
namespace {

TEST(RangeCoder, RoundTripsSkewedBitsNearTheirEntropy) {
  for (double p1 : {0.5, 0.1, 0.01, 0.001}) {
    std::mt19937 rng(7);
    std::bernoulli_distribution bern(p1);
    const int n = 200000;
    std::vector<int> bits(n);
    for (auto& b : bits) b = bern(rng);
    RangeEncoder enc;
    BitModel m;
    for (int b : bits) enc.encode(m, b);
    std::vector<uint8_t> bytes = enc.finish();

    RangeDecoder dec(bytes);
    BitModel md;
    for (int i = 0; i < n; ++i) ASSERT_EQ(dec.decode(md), bits[i]) << "bit " << i;
    EXPECT_TRUE(dec.finished_exactly()) << dec.position() << " of " << dec.size();

    const double h = -(p1 * std::log2(p1) + (1 - p1) * std::log2(1 - p1));
    const double bits_per_symbol = 8.0 * static_cast<double>(bytes.size()) / n;
    // Adaptive-model overhead grows as p1 shrinks (see range_coder.h).
    const double tolerance = p1 >= 0.1 ? 1.01 : p1 >= 0.01 ? 1.06 : 1.35;
    EXPECT_LT(bits_per_symbol, h * tolerance + 0.001) << "p1=" << p1;
    EXPECT_GT(bits_per_symbol, h * 0.98) << "p1=" << p1;
  }
}

TEST(RangeCoder, RawBitsAndModelsInterleave) {
  std::mt19937 rng(3);
  RangeEncoder enc;
  BitModel m[4];
  std::vector<uint32_t> values;
  for (int i = 0; i < 5000; ++i) {
    uint32_t v = rng();
    values.push_back(v);
    enc.encode(m[v & 3], (v >> 8) & 1);
    enc.encode_raw(v >> 8, 24);
  }
  auto bytes = enc.finish();
  RangeDecoder dec(bytes);
  BitModel md[4];
  for (uint32_t v : values) {
    ASSERT_EQ(dec.decode(md[v & 3]), static_cast<int>((v >> 8) & 1));
    ASSERT_EQ(dec.decode_raw(24), v >> 8);
  }
  EXPECT_TRUE(dec.finished_exactly());
}

TEST(RangeCoder, TruncatedStreamIsReportedNotOverread) {
  RangeEncoder enc;
  for (int i = 0; i < 1000; ++i) enc.encode_raw(static_cast<uint32_t>(i), 10);
  auto bytes = enc.finish();
  bytes.resize(bytes.size() / 2);
  RangeDecoder dec(bytes);
  for (int i = 0; i < 1000; ++i) dec.decode_raw(10);
  EXPECT_TRUE(dec.overrun());
  EXPECT_FALSE(dec.finished_exactly());
  // An empty stream decodes zeros and says so.
  RangeDecoder empty(std::span<const uint8_t>{});
  EXPECT_TRUE(empty.overrun());
}

TEST(IntegerCoder, RoundTripsExtremesAndRandomValues) {
  std::vector<uint32_t> u{0, 1, 2, 3, 7, 8, 255, 256, 65535, 1u << 31, 0xFFFFFFFEu, 0xFFFFFFFFu};
  // As many as u: the loops below index both.
  std::vector<int32_t> s{0, 1, -1, 2, -2, 1000, -1000, INT32_MAX, INT32_MIN, INT32_MIN + 1, 65535, -65536};
  std::mt19937 rng(11);
  std::geometric_distribution<uint32_t> geo(0.05);
  for (int i = 0; i < 20000; ++i) {
    u.push_back(geo(rng));
    s.push_back(static_cast<int32_t>(geo(rng)) * ((rng() & 1) ? 1 : -1));
  }
  RangeEncoder enc;
  UIntModel um;
  SIntModel sm;
  TreeModel<5> tm;
  for (size_t i = 0; i < u.size(); ++i) {
    um.encode(enc, u[i]);
    sm.encode(enc, s[i]);
    tm.encode(enc, u[i] & 31);
  }
  auto bytes = enc.finish();
  RangeDecoder dec(bytes);
  UIntModel umd;
  SIntModel smd;
  TreeModel<5> tmd;
  for (size_t i = 0; i < u.size(); ++i) {
    uint32_t a = 0;
    int32_t b = 0;
    ASSERT_TRUE(umd.decode(dec, &a));
    ASSERT_TRUE(smd.decode(dec, &b));
    ASSERT_EQ(a, u[i]);
    ASSERT_EQ(b, s[i]);
    ASSERT_EQ(tmd.decode(dec), u[i] & 31);
  }
  EXPECT_TRUE(dec.finished_exactly());
}

// Multi-symbol models: round trips near the entropy for a skewed and a flat
// distribution, every symbol reachable (including ones never seen before).
template <int N>
void check_symbols(const std::vector<double>& weights, double tolerance) {
  std::mt19937 rng(11);
  std::discrete_distribution<int> dist(weights.begin(), weights.end());
  const int n = 200000;
  std::vector<int> symbols(n);
  for (auto& s : symbols) s = dist(rng);
  // The last symbols: each of the N once, so that never-seen symbols are
  // coded after the model has adapted away from them.
  for (int s = 0; s < N; ++s) symbols.push_back(s);
  RangeEncoder enc;
  SymbolModel<N> m;
  for (int s : symbols) enc.encode(m, s);
  const std::vector<uint8_t> bytes = enc.finish();

  RangeDecoder dec(bytes);
  SymbolModel<N> md;
  for (size_t i = 0; i < symbols.size(); ++i) ASSERT_EQ(dec.decode(md), symbols[i]) << "symbol " << i;
  EXPECT_TRUE(dec.finished_exactly()) << dec.position() << " of " << dec.size();

  double total = 0, h = 0;
  for (double w : weights) total += w;
  for (double w : weights) {
    if (w > 0) h -= w / total * std::log2(w / total);
  }
  const double bits_per_symbol = 8.0 * static_cast<double>(bytes.size()) / n;
  EXPECT_LT(bits_per_symbol, h * tolerance + 0.01) << "N=" << N;
  EXPECT_GT(bits_per_symbol, h * 0.98) << "N=" << N;
}

TEST(SymbolModel, RoundTripsNearTheEntropy) {
  // Geometric magnitudes (what the coefficient coder sees), half the mass on 0.
  std::vector<double> geometric;
  for (int i = 0; i < 16; ++i) geometric.push_back(std::pow(0.5, i + 1));
  check_symbols<16>(geometric, 1.03);
  check_symbols<16>(std::vector<double>(16, 1.0), 1.01);
  std::vector<double> peaked(32, 0.0);
  peaked[17] = 0.9, peaked[16] = 0.05, peaked[18] = 0.05;  // most symbols never occur
  check_symbols<32>(peaked, 1.10);
  check_symbols<8>({0.3, 0.7, 0, 0, 0, 0, 0, 0}, 1.03);
}

TEST(SymbolModel, InterleavesWithBitsAndBinaryModels) {
  std::mt19937 rng(5);
  struct Item {
    int symbol;
    uint32_t bits;
    int nbits;
    int flag;
  };
  std::vector<Item> items(50000);
  for (auto& it : items) {
    it.symbol = static_cast<int>(rng() % 32 < 20 ? rng() % 3 : rng() % 32);
    it.nbits = static_cast<int>(rng() % 17);
    it.bits = it.nbits == 0 ? 0 : static_cast<uint32_t>(rng()) & ((1u << it.nbits) - 1);
    it.flag = static_cast<int>(rng() % 5 == 0);
  }
  RangeEncoder enc;
  SymbolModel<32> m;
  BitModel b;
  for (const auto& it : items) {
    enc.encode(m, it.symbol);
    enc.encode_bits(it.bits, it.nbits);
    enc.encode(b, it.flag);
  }
  const std::vector<uint8_t> bytes = enc.finish();
  RangeDecoder dec(bytes);
  SymbolModel<32> md;
  BitModel bd;
  for (size_t i = 0; i < items.size(); ++i) {
    ASSERT_EQ(dec.decode(md), items[i].symbol) << i;
    ASSERT_EQ(dec.decode_bits(items[i].nbits), items[i].bits) << i;
    ASSERT_EQ(dec.decode(bd), items[i].flag) << i;
  }
  EXPECT_TRUE(dec.finished_exactly());
}

TEST(SymbolModel, GarbageDecodesWithinTheAlphabetAndOverrunIsReported) {
  std::mt19937 rng(9);
  std::vector<uint8_t> garbage(64);
  for (auto& g : garbage) g = static_cast<uint8_t>(rng());
  RangeDecoder dec(garbage);
  SymbolModel<16> m;
  for (int i = 0; i < 10000; ++i) {
    const int s = dec.decode(m);
    ASSERT_GE(s, 0);
    ASSERT_LT(s, 16);
    ASSERT_LT(dec.decode_bits(5), 32u);
  }
  EXPECT_TRUE(dec.overrun());
}

TEST(BitModel, CostTracksProbability) {
  BitModel m;
  EXPECT_NEAR(m.cost(0) / 256.0, 1.0, 0.02);
  for (int i = 0; i < 2000; ++i) m.update(0);
  EXPECT_LT(m.cost(0), 10u);
  EXPECT_GT(m.cost(1), 256u * 6);
}

}  // namespace
}  // namespace meshseq::entropy
