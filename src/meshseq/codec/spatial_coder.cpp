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

// Rounded quotient, symmetric about zero (halves away from zero).
inline int64_t round_div(int64_t sum, int64_t n) { return sum >= 0 ? (sum + n / 2) / n : -((-sum + n / 2) / n); }

// The same in double precision, by a multiplication with 1/n, which gives
// the same integer and is several times faster than a 64-bit division:
// |sum / n| < 2^31 and n <= 1024, so the two roundings leave the quotient
// within 2^-20 of the true one, while a true quotient that is not a
// half-integer lies at least 2^-11 from one. Adding +-0.5 is exact at these
// magnitudes and the conversion truncates toward zero: round half away from
// zero without a libm call. IEEE arithmetic is the same everywhere (WASM
// included).
constexpr std::array<double, 1025> make_inverses() {
  std::array<double, 1025> r{};
  for (uint32_t n = 1; n < r.size(); ++n) r[n] = 1.0 / static_cast<double>(n);
  return r;
}
constexpr auto kInverse = make_inverses();
[[gnu::always_inline]] inline int64_t mean_of(int64_t sum, uint32_t n) {
  if (n >= kInverse.size()) [[unlikely]]
    return round_div(sum, n);
  const double q = static_cast<double>(sum) * kInverse[n];
  return static_cast<int64_t>(q >= 0 ? q + 0.5 : q - 0.5);
}

// Frames are coded in position layout (coding order, 3 values per vertex):
// a vertex's neighbours are then contiguous lookups.
inline int64_t value_at(const int32_t* frame, uint32_t position, int axis) {
  return frame[3 * size_t{position} + static_cast<size_t>(axis)];
}

// Vertex layout <-> position layout.
void gather(const int32_t* vertex_layout, const CodingGraph& g, int32_t* out) {
  for (size_t j = 0; j < g.order.size(); ++j) {
    const int32_t* v = vertex_layout + 3 * size_t{g.order[j]};
    out[3 * j] = v[0], out[3 * j + 1] = v[1], out[3 * j + 2] = v[2];
  }
}
// In vertex order: the writes go in sequence to `out` (a frame of the GOF's
// buffer, not in cache), the reads at random from the frame just coded
// (in cache); the other way round costs a tenth of the decoding time.
void scatter(const int32_t* position_layout, const CodingGraph& g, int32_t* out) {
  for (size_t i = 0; i < g.position.size(); ++i) {
    const int32_t* v = position_layout + 3 * size_t{g.position[i]};
    out[3 * i] = v[0], out[3 * i + 1] = v[1], out[3 * i + 2] = v[2];
  }
}

inline bool is_temporal(Predictor p) { return p == Predictor::kTemporalMean || p == Predictor::kTemporalParallelogram; }

// Spatial predictions of `frame` (values, or changes from `ref` when given)
// at position j.
struct Spatial {
  const int32_t* frame;
  const int32_t* ref;  // subtracted from frame when not null
  int64_t at(const CodingGraph&, uint32_t p, int axis) const {
    const int64_t v = value_at(frame, p, axis);
    return ref ? v - value_at(ref, p, axis) : v;
  }
  bool mean(const CodingGraph& g, uint32_t j, int axis, int64_t* out) const {
    const auto nb = g.causal(j);
    if (nb.empty()) return false;
    int64_t s = 0;
    for (uint32_t p : nb) s += at(g, p, axis);
    *out = mean_of(s, static_cast<uint32_t>(nb.size()));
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
      return s.parallelogram(g, j, axis, &a) ? mean_of(a + m, 2) : m;
    default:
      return m;
  }
}

// Sums over the causal neighbours of a position: of their values, of their
// reference values, and of their residual magnitudes (mag3), in one pass.
struct NeighbourSums {
  int64_t sum[3] = {0, 0, 0};
  int64_t ref_sum[3] = {0, 0, 0};
  uint32_t total = 0;
};

template <bool kValues, bool kReference, bool kMagnitudes>
inline __attribute__((always_inline)) void sum_neighbours(const uint32_t* nb, uint32_t count, const int32_t* cur,
                                                          const int32_t* ref, const uint32_t* mag3, NeighbourSums& s) {
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t p = nb[i];
    if constexpr (kMagnitudes) s.total += mag3[p];
    if constexpr (kValues) {
      const int32_t* v = cur + 3 * size_t{p};
      s.sum[0] += v[0], s.sum[1] += v[1], s.sum[2] += v[2];
    }
    if constexpr (kReference) {
      const int32_t* v = ref + 3 * size_t{p};
      s.ref_sum[0] += v[0], s.ref_sum[1] += v[1], s.ref_sum[2] += v[2];
    }
  }
}

// What the predictors of a frame's three axes need of the neighbours.
struct Needs {
  bool values = false, reference = false;
  explicit Needs(const Predictor chosen[3]) {
    for (int a = 0; a < 3; ++a) {
      reference |= is_temporal(chosen[a]);
      values |= chosen[a] != Predictor::kZero && chosen[a] != Predictor::kPrevious;
    }
  }
};

// The prediction of one axis of position j from its n causal neighbours'
// sums (as sum_neighbours() leaves them for Needs(chosen)).
inline __attribute__((always_inline)) int64_t predict_axis(Predictor p, int a, const NeighbourSums& s, uint32_t n,
                                                           const int32_t* cur, const int32_t* ref,
                                                           const std::array<int32_t, 3>& t, uint32_t j, bool lf) {
  if (p == Predictor::kZero) return 0;
  if (p == Predictor::kPrevious) return j > 0 ? value_at(cur, j - 1, a) : 0;
  const bool temporal = is_temporal(p);
  const int64_t base = temporal ? value_at(ref, j, a) : 0;
  if (n == 0) {
    // No coded neighbour: no change (temporal), the previous vertex (LF
    // values) or nothing (HF).
    return temporal ? base : (lf && j > 0 ? value_at(cur, j - 1, a) : 0);
  }
  const int64_t m = mean_of(temporal ? s.sum[a] - s.ref_sum[a] : s.sum[a], n);
  if (t[0] < 0 || p == Predictor::kMean || p == Predictor::kTemporalMean) return base + m;
  auto at = [&](int32_t q) {
    const int64_t v = value_at(cur, static_cast<uint32_t>(q), a);
    return temporal ? v - value_at(ref, static_cast<uint32_t>(q), a) : v;
  };
  const int64_t para = at(t[0]) + at(t[1]) - at(t[2]);
  if (p != Predictor::kMeanParallelogram) return base + para;
  // mean_of(para + m, 2), in integers.
  const int64_t h = para + m;
  return base + (h >= 0 ? (h + 1) >> 1 : -((1 - h) >> 1));
}

// Every predictor but kPrevious as one formula, for frames whose axes mix
// predictors (a third of the HF frames): with T = 1 for the temporal
// predictors (values less the reference), m the neighbours' mean and q the
// parallelogram (m where there is none), h = A m + B q rounded half away
// from zero by halving: (A, B) = (0, 0) kZero, (2, 0) kMean, (0, 2)
// kParallelogram, (1, 1) kMeanParallelogram (whose rounding this is). Equal
// to predict_axis(), without its branches on the predictor.
struct Weights {
  int64_t a = 0, b = 0, t = 0;
  bool zero = false;
  static bool of(Predictor p, Weights* w) {
    w->t = is_temporal(p) ? 1 : 0;
    w->zero = p == Predictor::kZero;
    switch (p) {
      case Predictor::kZero:
        w->a = 0, w->b = 0;
        return true;
      case Predictor::kMean:
      case Predictor::kTemporalMean:
        w->a = 2, w->b = 0;
        return true;
      case Predictor::kParallelogram:
      case Predictor::kTemporalParallelogram:
        w->a = 0, w->b = 2;
        return true;
      case Predictor::kMeanParallelogram:
        w->a = 1, w->b = 1;
        return true;
      default:
        return false;
    }
  }
};

template <bool kReference>
inline __attribute__((always_inline)) int64_t predict_weighted(const Weights& w, int a, const NeighbourSums& s,
                                                               uint32_t n, const int32_t* cur, const int32_t* ref,
                                                               const std::array<int32_t, 3>& t, uint32_t j, bool lf) {
  const int64_t base = kReference ? w.t * value_at(ref, j, a) : 0;
  if (n == 0) return w.zero ? 0 : (kReference && w.t ? base : (lf && j > 0 ? value_at(cur, j - 1, a) : 0));
  const int64_t m = mean_of(kReference ? s.sum[a] - w.t * s.ref_sum[a] : s.sum[a], n);
  int64_t q = m;
  if (t[0] >= 0) {
    auto at = [&](int32_t v) {
      const int64_t x = value_at(cur, static_cast<uint32_t>(v), a);
      return kReference ? x - w.t * value_at(ref, static_cast<uint32_t>(v), a) : x;
    };
    q = at(t[0]) + at(t[1]) - at(t[2]);
  }
  const int64_t h = w.a * m + w.b * q;
  return base + (h >= 0 ? (h + 1) >> 1 : -((1 - h) >> 1));
}

// All three axes of position j at once. Equal to predict_value() axis by axis.
inline void predict3(const Predictor chosen[3], const int32_t* cur, const int32_t* ref, const CodingGraph& g,
                     uint32_t j, bool lf, int64_t out[3]) {
  const Needs needs(chosen);
  const uint32_t* nb = g.neighbours.data() + g.offsets[j];
  const uint32_t n = g.offsets[j + 1] - g.offsets[j];
  NeighbourSums s;
  if (needs.values) {
    if (needs.reference) {
      sum_neighbours<true, true, false>(nb, n, cur, ref, nullptr, s);
    } else {
      sum_neighbours<true, false, false>(nb, n, cur, ref, nullptr, s);
    }
  }
  for (int a = 0; a < 3; ++a) out[a] = predict_axis(chosen[a], a, s, n, cur, ref, g.parallelogram[j], j, lf);
}

// code_frame's predictor template argument for predict_weighted().
constexpr int kWeighted = -2;

// Residual contexts (see the header).
constexpr int kBuckets = 8;
constexpr int kTemporal = 3;

// Buckets of twice the mean neighbour magnitude: 0, 1, 2, 3-4, 5-7, 8-11,
// 12-19, 20+.
constexpr std::array<uint8_t, 20> kBucketOf = {0, 1, 2, 3, 3, 4, 4, 4, 5, 5, 5, 5, 6, 6, 6, 6, 6, 6, 6, 6};
inline int bucket(uint32_t twice_mean) { return twice_mean < kBucketOf.size() ? kBucketOf[twice_mean] : 7; }

// Twice the mean of `count` magnitudes summing to `s`, rounded down, by a
// reciprocal for the common counts (contexts need only agree between
// encoder and decoder, which this integer formula does).
constexpr std::array<uint32_t, 65> make_reciprocals() {
  std::array<uint32_t, 65> r{};
  for (uint32_t c = 1; c < r.size(); ++c) r[c] = (1u << 16) / c;
  return r;
}
constexpr auto kReciprocal = make_reciprocals();
inline uint32_t twice_mean_of(uint32_t s, uint32_t count) {
  if (count == 0) return 0;
  if (count < kReciprocal.size()) return static_cast<uint32_t>((uint64_t{2} * s * kReciprocal[count]) >> 16);
  return 2 * s / count;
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
  [[gnu::always_inline]] bool bit(BitModel& m, int& b) {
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
  [[gnu::always_inline]] bool bit(BitModel& m, int& b) {
    b = dec.decode(m);
    return true;
  }
  bool mag(UIntModel& m, uint32_t& v) { return m.decode(dec, &v) && v < (1u << 30); }
  bool symbol(TreeModel<3>& m, uint32_t& v) {
    v = m.decode(dec);
    return true;
  }
};

// Position-layout buffers of a stream: the current frame, the previous one
// (the reference of the next), and the given reference of the first.
struct StreamBuffers {
  StreamBuffers(size_t n, SpatialScratch& s) : cur(s.cur), prev(s.prev), first_ref(s.first_ref) {
    cur.assign(3 * n, 0), prev.assign(3 * n, 0), first_ref.assign(3 * n, 0);
  }
  std::vector<int32_t>&cur, &prev, &first_ref;
  // The reference of frame k of `frames` in position layout, or null.
  const int32_t* ref_of(std::span<const SpatialFrame> frames, size_t k, const CodingGraph& g) {
    if (!frames[k].ref) return nullptr;
    if (k > 0 && frames[k].ref == frames[k - 1].values) return prev.data();
    gather(frames[k].ref, g, first_ref.data());
    return first_ref.data();
  }
};

// The residuals of one stream, coded (encoder) or decoded into the frames.
template <typename Coder>
bool code_stream(Coder& coder, std::span<const SpatialFrame> frames, const CodingGraph& g, bool lf,
                 SpatialScratch& scratch) {
  const uint32_t n = static_cast<uint32_t>(g.order.size());
  auto ctx = std::make_unique<Contexts>();
  StreamBuffers buf(n, scratch);
  // Residuals of the current and previous frame, by position and axis, and
  // their magnitudes summed over the axes (clamped), by position.
  std::vector<int32_t>&res = scratch.res, &prev_res = scratch.prev_res;
  std::vector<uint32_t>&mag3 = scratch.mag3, &prev_mag3 = scratch.prev_mag3;
  res.assign(3 * size_t{n}, 0), prev_res.assign(3 * size_t{n}, 0);
  mag3.assign(n, 0), prev_mag3.assign(n, 0);
  bool have_prev = false;
  for (size_t k = 0; k < frames.size(); ++k) {
    const SpatialFrame& f = frames[k];
    const int32_t* ref = buf.ref_of(frames, k, g);
    int32_t* cur = buf.cur.data();
    if constexpr (!Coder::kDecoding) gather(f.values, g, cur);
    Predictor chosen[3];
    for (int axis = 0; axis < 3; ++axis) {
      uint32_t id = (*f.predictors)[static_cast<size_t>(axis)];
      if (!coder.symbol(ctx->predictor[static_cast<size_t>(axis)], id)) return false;
      if (id >= kPredictorCount) return false;
      chosen[axis] = static_cast<Predictor>(id);
      if (is_temporal(chosen[axis]) && !ref) return false;
      (*f.predictors)[static_cast<size_t>(axis)] = static_cast<uint8_t>(id);
    }
    // The positions of the frame: a loop per combination of neighbour sums
    // and, for the common combinations of predictors, per predictors, so
    // that the inner loop tests neither (P = kWeighted: predict_weighted()
    // with the frame's weights; P = -1: the frame's own, at run time).
    Weights weights[3];
    bool weighted = true;
    for (int a = 0; a < 3; ++a) weighted &= Weights::of(chosen[a], &weights[a]);
    auto code_frame = [&]<bool kValues, bool kReference, int P0, int P1, int P2>() -> bool {
      for (uint32_t j = 0; j < n; ++j) {
        const uint32_t* nb_begin = g.neighbours.data() + g.offsets[j];
        const uint32_t count = g.offsets[j + 1] - g.offsets[j];
        const std::span<const uint32_t> nb(nb_begin, count);
        // The vertex's all-zero flag: context from the neighbours' total
        // residual magnitude and the vertex's own in the previous frame. The
        // per-axis contexts are only needed (and only computed) when it is not
        // all zero, which at useful rates is the rare case.
        NeighbourSums sums;
        sum_neighbours<kValues, kReference, true>(nb_begin, count, cur, ref, mag3.data(), sums);
        const uint32_t total = count == 0 && j > 0 ? mag3[j - 1] : sums.total;
        const uint32_t own_before = have_prev ? prev_mag3[j] : 0;
        int64_t pred[3], r[3] = {0, 0, 0};
        {
          const auto& t = g.parallelogram[j];
          if constexpr (P0 == kWeighted) {
            for (int a = 0; a < 3; ++a)
              pred[a] = predict_weighted<kReference>(weights[a], a, sums, count, cur, ref, t, j, lf);
          } else {
            pred[0] = predict_axis(P0 < 0 ? chosen[0] : static_cast<Predictor>(P0), 0, sums, count, cur, ref, t, j, lf);
            pred[1] = predict_axis(P1 < 0 ? chosen[1] : static_cast<Predictor>(P1), 1, sums, count, cur, ref, t, j, lf);
            pred[2] = predict_axis(P2 < 0 ? chosen[2] : static_cast<Predictor>(P2), 2, sums, count, cur, ref, t, j, lf);
          }
        }
        if constexpr (!Coder::kDecoding) {
          // spatial_quantize() put every value on the grid around its prediction.
          for (int axis = 0; axis < 3; ++axis) r[axis] = (value_at(cur, j, axis) - pred[axis]) / kFractionOne;
        }
        int any = r[0] != 0 || r[1] != 0 || r[2] != 0;
        if (!coder.bit(ctx->vertex_zero[static_cast<size_t>(bucket(twice_mean_of(total, std::max(count, 1u))))]
                                       [std::min<uint32_t>(own_before, 2)],
                       any)) {
          return false;
        }
        int bucket_of[3] = {0, 0, 0}, temporal_of[3] = {0, 0, 0}, sign_of[3] = {0, 0, 0};
        if (any) {
          uint32_t sum[3] = {0, 0, 0};
          int64_t signed_sum[3] = {0, 0, 0};
          auto add = [&](uint32_t p) {
            const int32_t* q = res.data() + 3 * size_t{p};
            for (int axis = 0; axis < 3; ++axis) sum[axis] += magnitude(q[axis]), signed_sum[axis] += q[axis];
          };
          if (count) {
            for (uint32_t p : nb) add(p);
          } else if (j > 0) {
            add(j - 1);
          }
          for (int axis = 0; axis < 3; ++axis) {
            bucket_of[axis] = bucket(twice_mean_of(sum[axis], std::max(count, 1u)));
            const uint32_t t = have_prev ? magnitude(prev_res[3 * size_t{j} + static_cast<size_t>(axis)]) : 0;
            temporal_of[axis] = static_cast<int>(std::min<uint32_t>(t, 2));
            sign_of[axis] = signed_sum[axis] == 0 ? 0 : (signed_sum[axis] > 0 ? 1 : 2);
          }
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
            if (!coder.mag(ctx->mag[static_cast<size_t>(axis)][static_cast<size_t>(std::min(bucket_of[axis], 3))],
                           m1)) {
              return false;
            }
            if constexpr (Coder::kDecoding) r[axis] = negative ? -(int64_t{m1} + 1) : int64_t{m1} + 1;
          }
        }
        mag3[j] = any ? std::min<uint32_t>(magnitude(r[0]) + magnitude(r[1]) + magnitude(r[2]), 1u << 16) : 0;
        // Out of range: |v| > kMaxSpatialValue, one test for the three axes.
        uint64_t out_of_range = 0;
        for (int axis = 0; axis < 3; ++axis) {
          res[3 * size_t{j} + static_cast<size_t>(axis)] = static_cast<int32_t>(r[axis]);
          if constexpr (Coder::kDecoding) {
            const int64_t v = pred[axis] + r[axis] * kFractionOne;
            out_of_range |= static_cast<uint64_t>(v + kMaxSpatialValue) > uint64_t{2 * kMaxSpatialValue};
            cur[3 * size_t{j} + static_cast<size_t>(axis)] = static_cast<int32_t>(v);
          }
        }
        if (out_of_range) return false;
      }
      return true;
    };
    const Needs needs(chosen);
    auto same = [&](int a, int b, int c) {
      return chosen[0] == static_cast<Predictor>(a) && chosen[1] == static_cast<Predictor>(b) &&
             chosen[2] == static_cast<Predictor>(c);
    };
    bool ok;
    if (same(4, 4, 4)) {
      ok = code_frame.template operator()<true, false, 4, 4, 4>();
    } else if (same(0, 0, 0)) {
      ok = code_frame.template operator()<false, false, 0, 0, 0>();
    } else if (same(2, 2, 2)) {
      ok = code_frame.template operator()<true, false, 2, 2, 2>();
    } else if (same(5, 5, 5)) {
      ok = code_frame.template operator()<true, true, 5, 5, 5>();
    } else if (same(6, 6, 6)) {
      ok = code_frame.template operator()<true, true, 6, 6, 6>();
    } else if (weighted && needs.reference) {
      ok = code_frame.template operator()<true, true, kWeighted, kWeighted, kWeighted>();
    } else if (weighted && needs.values) {
      ok = code_frame.template operator()<true, false, kWeighted, kWeighted, kWeighted>();
    } else if (!needs.values) {
      ok = code_frame.template operator()<false, false, -1, -1, -1>();
    } else if (needs.reference) {
      ok = code_frame.template operator()<true, true, -1, -1, -1>();
    } else {
      ok = code_frame.template operator()<true, false, -1, -1, -1>();
    }
    if (!ok) return false;
    if constexpr (Coder::kDecoding) scatter(cur, g, f.values);
    std::swap(buf.cur, buf.prev);
    std::swap(res, prev_res);
    std::swap(mag3, prev_mag3);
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

}  // namespace

int64_t predict_value(Predictor p, const int32_t* cur, const int32_t* ref, const CodingGraph& graph, uint32_t j,
                      int axis, bool lf) {
  switch (p) {
    case Predictor::kZero:
      return 0;
    case Predictor::kPrevious:
      return j > 0 ? value_at(cur, j - 1, axis) : 0;
    case Predictor::kTemporalMean:
    case Predictor::kTemporalParallelogram:
      if (ref) return value_at(ref, j, axis) + spatial_prediction(p, Spatial{cur, ref}, graph, j, axis, lf);
      [[fallthrough]];
    default:
      return spatial_prediction(p, Spatial{cur, nullptr}, graph, j, axis, lf);
  }
}

void spatial_quantize(std::span<const SpatialFrame> frames, const CodingGraph& g, bool lf) {
  const uint32_t n = static_cast<uint32_t>(g.order.size());
  const std::span<const Predictor> candidates =
      lf ? std::span<const Predictor>(kLfCandidates) : std::span<const Predictor>(kHfCandidates);
  SpatialScratch scratch;
  StreamBuffers buf(n, scratch);
  // The unquantized values on the fixed-point grid (position layout), for
  // choosing predictors, and the inputs in position layout.
  std::vector<int32_t> approx(3 * size_t{n}), approx_prev;
  std::vector<double> x(3 * size_t{n});
  for (size_t k = 0; k < frames.size(); ++k) {
    const SpatialFrame& f = frames[k];
    const int32_t* ref = buf.ref_of(frames, k, g);
    for (uint32_t j = 0; j < n; ++j) {
      for (size_t a = 0; a < 3; ++a) {
        x[3 * j + a] =
            static_cast<double>(f.input[3 * size_t{g.order[j]} + a]) * kFractionOne / static_cast<double>(f.step[a]);
        const double clamped =
            std::clamp(x[3 * j + a], -static_cast<double>(kMaxSpatialValue), static_cast<double>(kMaxSpatialValue));
        approx[3 * j + a] = static_cast<int32_t>(clamped >= 0 ? clamped + 0.5 : clamped - 0.5);
      }
    }
    const int32_t* approx_ref = approx_prev.empty() ? ref : approx_prev.data();
    // Every candidate's cost, estimated on every 4th vertex (the choice needs
    // the trend only), all axes and candidates in one pass, from neighbour
    // sums computed once per vertex (the predictions predict3() gives).
    uint64_t cost[kPredictorCount][3] = {};
    for (uint32_t j = 0; j < n; j += 4) {
      const uint32_t* nb = g.neighbours.data() + g.offsets[j];
      const uint32_t count = g.offsets[j + 1] - g.offsets[j];
      NeighbourSums sums;
      if (ref) {
        sum_neighbours<true, true, false>(nb, count, approx.data(), approx_ref, nullptr, sums);
      } else {
        sum_neighbours<true, false, false>(nb, count, approx.data(), approx_ref, nullptr, sums);
      }
      for (Predictor p : candidates) {
        if (is_temporal(p) && !ref) continue;
        for (int axis = 0; axis < 3; ++axis) {
          const int64_t pred = predict_axis(p, axis, sums, count, approx.data(), approx_ref, g.parallelogram[j], j, lf);
          cost[static_cast<size_t>(p)][axis] += residual_cost((value_at(approx.data(), j, axis) - pred) / kFractionOne);
        }
      }
    }
    for (int axis = 0; axis < 3; ++axis) {
      uint64_t best = UINT64_MAX;
      Predictor choice = candidates.front();
      for (Predictor p : candidates) {
        if (is_temporal(p) && !ref) continue;
        if (cost[static_cast<size_t>(p)][axis] < best) best = cost[static_cast<size_t>(p)][axis], choice = p;
      }
      (*f.predictors)[static_cast<size_t>(axis)] = static_cast<uint8_t>(choice);
    }
    // DPCM: quantize each value around its prediction from the decoded ones.
    int32_t* cur = buf.cur.data();
    const Predictor chosen[3] = {static_cast<Predictor>((*f.predictors)[0]), static_cast<Predictor>((*f.predictors)[1]),
                                 static_cast<Predictor>((*f.predictors)[2])};
    for (uint32_t j = 0; j < n; ++j) {
      int64_t preds[3];
      predict3(chosen, cur, ref, g, j, lf, preds);
      for (int axis = 0; axis < 3; ++axis) {
        const int64_t pred = preds[axis];
        // Round |e| - kDeadZone half up, by truncation (no libm call); keep
        // the value within the decoder's range.
        const double e = (x[3 * size_t{j} + static_cast<size_t>(axis)] - static_cast<double>(pred)) / kFractionOne;
        const double magnitude_rounded = std::max(0.0, std::abs(e) + 0.5 - kDeadZone);
        int64_t r = static_cast<int64_t>(std::min(magnitude_rounded, 4.0e9));
        if (e < 0) r = -r;
        int64_t v = pred + r * kFractionOne;
        if (v > kMaxSpatialValue) v = pred + (kMaxSpatialValue - pred) / kFractionOne * kFractionOne;
        if (v < -kMaxSpatialValue) v = pred - (kMaxSpatialValue + pred) / kFractionOne * kFractionOne;
        cur[3 * size_t{j} + static_cast<size_t>(axis)] = static_cast<int32_t>(v);
      }
    }
    scatter(cur, g, f.values);
    std::swap(buf.cur, buf.prev);
    approx_prev = approx;
  }
}

std::vector<uint8_t> encode_spatial(std::span<const SpatialFrame> frames, const CodingGraph& graph, bool lf) {
  Encoding e;
  SpatialScratch scratch;
  code_stream(e, frames, graph, lf, scratch);
  return e.enc.finish();
}

bool decode_spatial(std::span<const uint8_t> bytes, std::span<const SpatialFrame> frames, const CodingGraph& graph,
                    bool lf, SpatialScratch* scratch) {
  Decoding d{RangeDecoder(bytes)};
  SpatialScratch own;
  return code_stream(d, frames, graph, lf, scratch ? *scratch : own) && d.dec.finished_exactly();
}

}  // namespace meshseq::codec
