#include "meshseq/codec/spatial_coder.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <memory>

#include "meshseq/entropy/integer_coder.h"

namespace meshseq::codec {
namespace {

using entropy::BitModel;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::TreeModel;
using entropy::UIntModel;

// Rounded quotient, symmetric about zero (integers only: both sides agree).
inline int64_t round_div(int64_t sum, int64_t n) {
  return sum >= 0 ? (sum + n / 2) / n : -((-sum + n / 2) / n);
}

inline int64_t value_at(const int32_t* frame, const CodingGraph& g, uint32_t position, int axis) {
  return frame[3 * size_t{g.order[position]} + static_cast<size_t>(axis)];
}

inline bool is_temporal(Predictor p) {
  return p == Predictor::kTemporalMean || p == Predictor::kTemporalParallelogram;
}

// Spatial predictions of `frame` (values, or changes from `ref` when given)
// at position j.
struct Spatial {
  const int32_t* frame;
  const int32_t* ref;  // subtracted from frame when not null
  int64_t at(const CodingGraph& g, uint32_t p, int axis) const {
    const int64_t v = value_at(frame, g, p, axis);
    return ref ? v - value_at(ref, g, p, axis) : v;
  }
  bool mean(const CodingGraph& g, uint32_t j, int axis, int64_t* out) const {
    const auto nb = g.causal(j);
    if (nb.empty()) return false;
    int64_t s = 0;
    for (uint32_t p : nb) s += at(g, p, axis);
    *out = round_div(s, static_cast<int64_t>(nb.size()));
    return true;
  }
  bool parallelogram(const CodingGraph& g, uint32_t j, int axis, int64_t* out) const {
    const auto& t = g.parallelogram[j];
    if (t[0] < 0) return false;
    *out = at(g, static_cast<uint32_t>(t[0]), axis) + at(g, static_cast<uint32_t>(t[1]), axis) -
           at(g, static_cast<uint32_t>(t[2]), axis);
    return true;
  }
};

int64_t spatial_prediction(Predictor p, const Spatial& s, const CodingGraph& g, uint32_t j, int axis, bool lf) {
  int64_t m = 0, a = 0;
  if (!s.mean(g, j, axis, &m)) {
    // No coded neighbour: no change (temporal), the previous vertex (LF
    // values) or nothing (HF).
    if (s.ref) return 0;
    return lf && j > 0 ? s.at(g, j - 1, axis) : 0;
  }
  switch (p) {
    case Predictor::kParallelogram:
    case Predictor::kTemporalParallelogram:
      return s.parallelogram(g, j, axis, &a) ? a : m;
    case Predictor::kMeanParallelogram:
      return s.parallelogram(g, j, axis, &a) ? round_div(a + m, 2) : m;
    default:
      return m;
  }
}

// Residual contexts (see the header).
constexpr int kBuckets = 8;
constexpr int kTemporal = 3;

inline int bucket(uint32_t twice_mean) {
  if (twice_mean < 3) return static_cast<int>(twice_mean);  // 0, 1, 2
  if (twice_mean < 5) return 3;
  if (twice_mean < 8) return 4;
  if (twice_mean < 12) return 5;
  if (twice_mean < 20) return 6;
  return 7;
}

inline uint32_t magnitude(int64_t v) { return static_cast<uint32_t>(std::min<int64_t>(std::llabs(v), 1 << 20)); }

struct Contexts {
  std::array<std::array<BitModel, kTemporal>, kBuckets> vertex_zero{};
  std::array<std::array<std::array<std::array<BitModel, 2>, kTemporal>, kBuckets>, 3> zero{};
  std::array<std::array<BitModel, 3>, 3> sign{};
  std::array<std::array<UIntModel, 4>, 3> mag{};
  std::array<TreeModel<3>, 3> predictor{};
};

struct Encoding {
  static constexpr bool kDecoding = false;
  RangeEncoder enc;
  bool bit(BitModel& m, int& b) {
    enc.encode(m, b);
    return true;
  }
  bool mag(UIntModel& m, uint32_t& v) {
    m.encode(enc, v);
    return true;
  }
  bool symbol(TreeModel<3>& m, uint32_t& v) {
    m.encode(enc, v);
    return true;
  }
};

struct Decoding {
  static constexpr bool kDecoding = true;
  RangeDecoder dec;
  bool bit(BitModel& m, int& b) {
    b = dec.decode(m);
    return true;
  }
  bool mag(UIntModel& m, uint32_t& v) { return m.decode(dec, &v) && v < (1u << 30); }
  bool symbol(TreeModel<3>& m, uint32_t& v) {
    v = m.decode(dec);
    return true;
  }
};

// The residuals of one stream, coded (encoder) or decoded into the frames.
template <typename Coder>
bool code_stream(Coder& coder, std::span<const SpatialFrame> frames, const CodingGraph& g, bool lf) {
  const uint32_t n = static_cast<uint32_t>(g.order.size());
  auto ctx = std::make_unique<Contexts>();
  // Residuals of the current and previous frame, by position and axis.
  std::vector<int32_t> res(3 * size_t{n}, 0), prev_res(3 * size_t{n}, 0);
  bool have_prev = false;
  for (const SpatialFrame& f : frames) {
    Predictor chosen[3];
    for (int axis = 0; axis < 3; ++axis) {
      uint32_t id = (*f.predictors)[static_cast<size_t>(axis)];
      if (!coder.symbol(ctx->predictor[static_cast<size_t>(axis)], id)) return false;
      if (id >= kPredictorCount) return false;
      chosen[axis] = static_cast<Predictor>(id);
      if (is_temporal(chosen[axis]) && !f.ref) return false;
      (*f.predictors)[static_cast<size_t>(axis)] = static_cast<uint8_t>(id);
    }
    for (uint32_t j = 0; j < n; ++j) {
      const auto nb = g.causal(j);
      int bucket_of[3], temporal_of[3], sign_of[3];
      uint32_t spatial_max = 0, temporal_sum = 0;
      for (int axis = 0; axis < 3; ++axis) {
        uint32_t s = 0;
        int64_t signed_sum = 0;
        uint32_t count = static_cast<uint32_t>(nb.size());
        if (count) {
          for (uint32_t p : nb) {
            const int32_t r = res[3 * size_t{p} + static_cast<size_t>(axis)];
            s += magnitude(r), signed_sum += r;
          }
        } else if (j > 0) {
          const int32_t r = res[3 * size_t{j - 1} + static_cast<size_t>(axis)];
          s = magnitude(r), signed_sum = r, count = 1;
        }
        const uint32_t twice_mean = count ? (2 * s + count / 2) / count : 0;
        bucket_of[axis] = bucket(twice_mean);
        spatial_max = std::max(spatial_max, twice_mean);
        const uint32_t t = have_prev ? magnitude(prev_res[3 * size_t{j} + static_cast<size_t>(axis)]) : 0;
        temporal_of[axis] = static_cast<int>(std::min<uint32_t>(t, 2));
        temporal_sum += t;
        sign_of[axis] = signed_sum == 0 ? 0 : (signed_sum > 0 ? 1 : 2);
      }
      int64_t pred[3], r[3] = {0, 0, 0};
      for (int axis = 0; axis < 3; ++axis) {
        pred[axis] = predict_value(chosen[axis], f.values, f.ref, g, j, axis, lf);
        if constexpr (!Coder::kDecoding) {
          // spatial_quantize() put every value on the grid around its prediction.
          r[axis] = (value_at(f.values, g, j, axis) - pred[axis]) / kFractionOne;
        }
      }
      int any = r[0] != 0 || r[1] != 0 || r[2] != 0;
      if (!coder.bit(ctx->vertex_zero[static_cast<size_t>(bucket(spatial_max))][std::min<uint32_t>(temporal_sum, 2)],
                     any)) {
        return false;
      }
      if (any) {
        bool earlier_nonzero = false;
        for (int axis = 0; axis < 3; ++axis) {
          int nonzero = r[axis] != 0;
          // The last axis of a vertex with a nonzero residual and two zero
          // ones is known to be nonzero.
          if (axis < 2 || earlier_nonzero) {
            if (!coder.bit(ctx->zero[static_cast<size_t>(axis)][static_cast<size_t>(bucket_of[axis])]
                                    [static_cast<size_t>(temporal_of[axis])][earlier_nonzero],
                           nonzero)) {
              return false;
            }
          } else {
            nonzero = 1;
          }
          if (!nonzero) continue;
          earlier_nonzero = true;
          int negative = r[axis] < 0;
          if (!coder.bit(ctx->sign[static_cast<size_t>(axis)][static_cast<size_t>(sign_of[axis])], negative)) {
            return false;
          }
          uint32_t m1 = 0;
          // The exact magnitude (|r| <= 2^27: values and predictions stay
          // within +-kMaxSpatialValue), not magnitude(), which caps at 2^20
          // for the contexts.
          if constexpr (!Coder::kDecoding) m1 = static_cast<uint32_t>(std::llabs(r[axis])) - 1;
          if (!coder.mag(ctx->mag[static_cast<size_t>(axis)][static_cast<size_t>(std::min(bucket_of[axis], 3))], m1)) {
            return false;
          }
          if constexpr (Coder::kDecoding) r[axis] = negative ? -(int64_t{m1} + 1) : int64_t{m1} + 1;
        }
      }
      for (int axis = 0; axis < 3; ++axis) {
        res[3 * size_t{j} + static_cast<size_t>(axis)] = static_cast<int32_t>(r[axis]);
        if constexpr (Coder::kDecoding) {
          const int64_t v = pred[axis] + r[axis] * kFractionOne;
          if (v > kMaxSpatialValue || v < -kMaxSpatialValue) return false;
          f.values[3 * size_t{g.order[j]} + static_cast<size_t>(axis)] = static_cast<int32_t>(v);
        }
      }
    }
    std::swap(res, prev_res);
    have_prev = true;
  }
  return true;
}

constexpr Predictor kLfCandidates[] = {Predictor::kPrevious,      Predictor::kMean,
                                       Predictor::kParallelogram, Predictor::kMeanParallelogram,
                                       Predictor::kTemporalMean,  Predictor::kTemporalParallelogram};
constexpr Predictor kHfCandidates[] = {Predictor::kZero, Predictor::kMean, Predictor::kParallelogram,
                                       Predictor::kMeanParallelogram};

// Approximate cost in bits of a residual, for the choice of predictor (an
// Exp-Golomb length; zeros are cheap).
inline uint32_t residual_cost(int64_t r) {
  if (r == 0) return 1;
  return 2 * static_cast<uint32_t>(std::bit_width(static_cast<uint64_t>(std::llabs(r)))) + 2;
}

// Residuals within 0.5 + kDeadZone steps of the prediction are coded as
// zero: a zero costs a fraction of a bit where +-1 costs several, and the
// extra error is small (measured: 3-8 % fewer bits at equal KG error on the
// four test sequences, best between 0.08 and 0.15).
constexpr double kDeadZone = 0.12;

inline int32_t to_fixed(double x, float step) {
  const double v = std::nearbyint(x * kFractionOne / static_cast<double>(step));
  return static_cast<int32_t>(std::clamp(v, -static_cast<double>(kMaxSpatialValue), static_cast<double>(kMaxSpatialValue)));
}

}  // namespace

int64_t predict_value(Predictor p, const int32_t* cur, const int32_t* ref, const CodingGraph& graph, uint32_t j,
                      int axis, bool lf) {
  switch (p) {
    case Predictor::kZero:
      return 0;
    case Predictor::kPrevious:
      return j > 0 ? value_at(cur, graph, j - 1, axis) : 0;
    case Predictor::kTemporalMean:
    case Predictor::kTemporalParallelogram:
      if (ref) return value_at(ref, graph, j, axis) + spatial_prediction(p, Spatial{cur, ref}, graph, j, axis, lf);
      [[fallthrough]];
    default:
      return spatial_prediction(p, Spatial{cur, nullptr}, graph, j, axis, lf);
  }
}

void spatial_quantize(std::span<const SpatialFrame> frames, const CodingGraph& g, bool lf) {
  const uint32_t n = static_cast<uint32_t>(g.order.size());
  const std::span<const Predictor> candidates = lf ? std::span<const Predictor>(kLfCandidates)
                                                   : std::span<const Predictor>(kHfCandidates);
  // The unquantized values on the fixed-point grid, for choosing predictors.
  std::vector<int32_t> approx(3 * size_t{n}), approx_prev;
  const int32_t* approx_ref = nullptr;
  for (const SpatialFrame& f : frames) {
    for (size_t i = 0; i < approx.size(); ++i) approx[i] = to_fixed(f.input[i], f.step[i % 3]);
    if (!approx_ref && f.ref) approx_ref = f.ref;  // the stream's given reference
    for (int axis = 0; axis < 3; ++axis) {
      uint64_t best = UINT64_MAX;
      Predictor choice = candidates.front();
      for (Predictor p : candidates) {
        if (is_temporal(p) && !f.ref) continue;
        // Estimated on every 4th vertex: the choice needs the trend only.
        uint64_t cost = 0;
        for (uint32_t j = 0; j < n; j += 4) {
          const int64_t pred = predict_value(p, approx.data(), approx_ref, g, j, axis, lf);
          cost += residual_cost((value_at(approx.data(), g, j, axis) - pred) / kFractionOne);
        }
        if (cost < best) best = cost, choice = p;
      }
      (*f.predictors)[static_cast<size_t>(axis)] = static_cast<uint8_t>(choice);
    }
    // DPCM: quantize each value around its prediction from the decoded ones.
    for (uint32_t j = 0; j < n; ++j) {
      const size_t v = g.order[j];
      for (int axis = 0; axis < 3; ++axis) {
        const auto p = static_cast<Predictor>((*f.predictors)[static_cast<size_t>(axis)]);
        const int64_t pred = predict_value(p, f.values, f.ref, g, j, axis, lf);
        const double x = static_cast<double>(f.input[3 * v + static_cast<size_t>(axis)]) * kFractionOne /
                         static_cast<double>(f.step[static_cast<size_t>(axis)]);
        const double lo = (-static_cast<double>(kMaxSpatialValue) - static_cast<double>(pred)) / kFractionOne;
        const double hi = (static_cast<double>(kMaxSpatialValue) - static_cast<double>(pred)) / kFractionOne;
        const double e = (x - static_cast<double>(pred)) / kFractionOne;
        const double rounded = e >= 0 ? std::floor(e + 0.5 - kDeadZone) : -std::floor(-e + 0.5 - kDeadZone);
        const double r = std::clamp(rounded, std::ceil(lo), std::floor(hi));
        f.values[3 * v + static_cast<size_t>(axis)] = static_cast<int32_t>(pred + static_cast<int64_t>(r) * kFractionOne);
      }
    }
    approx_prev = approx;
    approx_ref = approx_prev.data();
  }
}

std::vector<uint8_t> encode_spatial(std::span<const SpatialFrame> frames, const CodingGraph& graph, bool lf) {
  Encoding e;
  code_stream(e, frames, graph, lf);
  return e.enc.finish();
}

bool decode_spatial(std::span<const uint8_t> bytes, std::span<const SpatialFrame> frames, const CodingGraph& graph,
                    bool lf) {
  Decoding d{RangeDecoder(bytes)};
  return code_stream(d, frames, graph, lf) && d.dec.finished_exactly();
}

}  // namespace meshseq::codec
