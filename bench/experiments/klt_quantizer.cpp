#include "klt_quantizer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace meshseq::experiments {
namespace {

using codec::CodingGraph;
using codec::kFractionOne;
using codec::kMaxSpatialValue;
using codec::Predictor;
using codec::SpatialFrame;

// The coder's residual contexts (spatial_coder.cpp): buckets of twice the
// neighbours' mean magnitude on the axis, and the same vertex's magnitude in
// the previous frame of the stream (0, 1, 2+).
constexpr std::array<int, 20> kBucketOf = {0, 1, 2, 3, 3, 4, 4, 4, 5, 5, 5, 5, 6, 6, 6, 6, 6, 6, 6, 6};
int bucket(uint32_t twice_mean) { return twice_mean < kBucketOf.size() ? kBucketOf[twice_mean] : 7; }

// Adaptive estimate of a nonzero's probability per context (counts halved
// when they grow, as an adaptive binary model forgets).
struct ZeroStats {
  std::array<std::array<double, 3>, 8> nonzero{}, total{};
  ZeroStats() {
    for (auto& a : nonzero) a.fill(0.5);
    for (auto& a : total) a.fill(1.0);
  }
  double p(int b, int t) const { return std::clamp(nonzero[b][t] / total[b][t], 1e-3, 1 - 1e-3); }
  void add(int b, int t, bool nz) {
    nonzero[b][t] += nz, total[b][t] += 1;
    if (total[b][t] > 256) nonzero[b][t] *= 0.5, total[b][t] *= 0.5;
  }
};

// Bits of |r| = m >= 1 after the nonzero flag: sign and an Exp-Golomb
// magnitude of m - 1 (the coder's adaptive one spends less: close enough
// for the choice).
double magnitude_bits(int64_t m) {
  const double k = std::floor(std::log2(static_cast<double>(m)));
  return 1.0 + 2.0 * k + 1.0;
}

void requantize(const SpatialFrame& f, const int32_t* ref, const CodingGraph& g, bool lf, const QuantizerOptions& o,
                std::vector<int32_t>& cur, std::vector<int32_t>& res, const std::vector<int32_t>* prev_res,
                ZeroStats& stats) {
  const uint32_t n = static_cast<uint32_t>(g.order.size());
  for (uint32_t j = 0; j < n; ++j) {
    const auto nb = g.causal(j);
    for (int a = 0; a < 3; ++a) {
      const auto p = static_cast<Predictor>((*f.predictors)[static_cast<size_t>(a)]);
      const int64_t pred = codec::predict_value(p, cur.data(), ref, g, j, a, lf);
      const double x = static_cast<double>(f.input[3 * size_t{g.order[j]} + static_cast<size_t>(a)]) * kFractionOne /
                       static_cast<double>(f.step[static_cast<size_t>(a)]);
      const double e = (x - static_cast<double>(pred)) / kFractionOne;
      int64_t r = 0;
      uint32_t s = 0;
      for (uint32_t q : nb) s += static_cast<uint32_t>(std::min<int64_t>(std::llabs(res[3 * size_t{q} + a]), 1 << 20));
      const uint32_t count = static_cast<uint32_t>(nb.size());
      const int b = bucket(count ? 2 * s / count : 0);
      const int t = prev_res ? static_cast<int>(std::min<int64_t>(std::llabs((*prev_res)[3 * size_t{j} + a]), 2)) : 0;
      if (!o.rdoq) {
        const double m = std::max(0.0, std::abs(e) + 0.5 - o.dead_zone);
        r = static_cast<int64_t>(std::min(m, 4.0e9));
        if (e < 0) r = -r;
      } else {
        const int64_t r0 = std::llround(e);
        const double pnz = stats.p(b, t);
        auto cost = [&](int64_t c) {
          const double d = e - static_cast<double>(c);
          const double bits = c == 0 ? -std::log2(1 - pnz) : -std::log2(pnz) + magnitude_bits(std::llabs(c));
          return d * d + o.mu * bits;
        };
        r = r0;
        if (r0 != 0) {
          const int64_t r1 = r0 > 0 ? r0 - 1 : r0 + 1;
          if (cost(r1) < cost(r0)) r = r1;
        }
      }
      stats.add(b, t, r != 0);
      int64_t v = pred + r * kFractionOne;
      if (v > kMaxSpatialValue) v = pred + (kMaxSpatialValue - pred) / kFractionOne * kFractionOne;
      if (v < -kMaxSpatialValue) v = pred - (kMaxSpatialValue + pred) / kFractionOne * kFractionOne;
      cur[3 * size_t{j} + static_cast<size_t>(a)] = static_cast<int32_t>(v);
      res[3 * size_t{j} + static_cast<size_t>(a)] = static_cast<int32_t>((v - pred) / kFractionOne);
    }
  }
}

}  // namespace

void quantize_frames(std::span<const SpatialFrame> frames, const CodingGraph& g, bool lf, const QuantizerOptions& o) {
  // The codec's quantizer chooses the predictors (on the unquantized values,
  // whatever the rounding rule).
  codec::spatial_quantize(frames, g, lf);
  if (o.codec) return;
  const size_t n = g.order.size();
  std::vector<int32_t> cur(3 * n), ref(3 * n), res(3 * n), prev_res;
  ZeroStats stats;
  for (size_t k = 0; k < frames.size(); ++k) {
    const SpatialFrame& f = frames[k];
    if (f.ref) {
      for (size_t j = 0; j < n; ++j) {
        for (size_t a = 0; a < 3; ++a) ref[3 * j + a] = f.ref[3 * size_t{g.order[j]} + a];
      }
    }
    std::fill(cur.begin(), cur.end(), 0);
    requantize(f, f.ref ? ref.data() : nullptr, g, lf, o, cur, res, k ? &prev_res : nullptr, stats);
    for (size_t j = 0; j < n; ++j) {
      for (size_t a = 0; a < 3; ++a) f.values[3 * size_t{g.order[j]} + a] = cur[3 * j + a];
    }
    prev_res = res;
  }
}

}  // namespace meshseq::experiments
