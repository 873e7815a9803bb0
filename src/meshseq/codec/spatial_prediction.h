// The default profile's spatial prediction (spatial_coder.h lists the
// predictors): the neighbour sums and the predictions of a position, shared
// by the quantizer (spatial_quantizer.cpp), which chooses predictors and
// quantizes around them, and the residual coder (spatial_coder.cpp), which
// must predict exactly alike. Inline: these are the decoder's inner loop.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/spatial_coder.h"

namespace meshseq::codec::spatial {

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
inline constexpr auto kInverse = make_inverses();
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
inline void gather(const int32_t* vertex_layout, const CodingGraph& g, int32_t* out) {
  for (size_t j = 0; j < g.order.size(); ++j) {
    const int32_t* v = vertex_layout + 3 * size_t{g.order[j]};
    out[3 * j] = v[0], out[3 * j + 1] = v[1], out[3 * j + 2] = v[2];
  }
}
// In vertex order: the writes go in sequence to `out` (a frame of the GOF's
// buffer, not in cache), the reads at random from the frame just coded
// (in cache); the other way round is much slower (docs/DECISIONS.md,
// "Decoder speed").
inline void scatter(const int32_t* position_layout, const CodingGraph& g, int32_t* out) {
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

inline int64_t spatial_prediction(Predictor p, const Spatial& s, const CodingGraph& g, uint32_t j, int axis, bool lf) {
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

}  // namespace meshseq::codec::spatial
