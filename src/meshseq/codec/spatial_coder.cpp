#include "meshseq/codec/spatial_coder.h"

#include <algorithm>
#include <cstdlib>
#include <memory>

#include "meshseq/codec/spatial_prediction.h"
#include "meshseq/codec/stream_fault.h"
#include "meshseq/entropy/integer_coder.h"

namespace meshseq::codec {
namespace {

using entropy::BitModel;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::TreeModel;
using entropy::UIntModel;
using namespace spatial;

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

// The two sides of one traversal (and the decoder diagnosing a stream that
// failed, stream_fault.h).
struct Encoding {
  static constexpr bool kDecoding = false, kDiagnosing = false;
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
  static constexpr bool kDecoding = true, kDiagnosing = false;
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

struct Diagnosing : Decoding {
  static constexpr bool kDiagnosing = true;
  StreamFault fault;
};

// code_frame's predictor template arguments: a Predictor, or one of these.
constexpr int kRuntime = -1;   // the frame's own predictors, read at run time
constexpr int kWeighted = -2;  // predict_weighted() with the frame's weights
constexpr int as_argument(Predictor p) { return static_cast<int>(p); }

// Reads (decoder) or writes (encoder) the predictors of frame k's three axes.
template <typename Coder>
[[gnu::always_inline]] inline bool code_predictors(Coder& coder, Contexts& ctx, const SpatialFrame& f,
                                                   const int32_t* ref, size_t k, Predictor chosen[3]) {
  for (int axis = 0; axis < 3; ++axis) {
    uint32_t id = (*f.predictors)[static_cast<size_t>(axis)];
    if (!coder.symbol(ctx.predictor[static_cast<size_t>(axis)], id)) return false;
    if (id >= kPredictorCount) {
      return fail(coder, [&] { return StreamFault{"unknown predictor " + std::to_string(id), int64_t(k), -1, axis}; });
    }
    chosen[axis] = static_cast<Predictor>(id);
    if (is_temporal(chosen[axis]) && !ref) {
      return fail(coder, [&] {
        return StreamFault{"a temporal predictor without a previous frame", int64_t(k), -1, axis};
      });
    }
    (*f.predictors)[static_cast<size_t>(axis)] = static_cast<uint8_t>(id);
  }
  return true;
}

// Runs code_frame's loop specialised for the frame's predictors: for the
// common combinations the predictors themselves, else predict_weighted()
// where it applies, else the predictors read at run time; in each case only
// the neighbour sums they need.
template <typename CodeFrame>
[[gnu::always_inline]] inline bool dispatch(const Predictor chosen[3], bool weighted, CodeFrame& code_frame) {
  const Needs needs(chosen);
  auto same = [&](Predictor p) { return chosen[0] == p && chosen[1] == p && chosen[2] == p; };
  constexpr int kMP = as_argument(Predictor::kMeanParallelogram), kZ = as_argument(Predictor::kZero);
  constexpr int kM = as_argument(Predictor::kMean), kTM = as_argument(Predictor::kTemporalMean);
  constexpr int kTP = as_argument(Predictor::kTemporalParallelogram);
  if (same(Predictor::kMeanParallelogram)) return code_frame.template operator()<true, false, kMP, kMP, kMP>();
  if (same(Predictor::kZero)) return code_frame.template operator()<false, false, kZ, kZ, kZ>();
  if (same(Predictor::kMean)) return code_frame.template operator()<true, false, kM, kM, kM>();
  if (same(Predictor::kTemporalMean)) return code_frame.template operator()<true, true, kTM, kTM, kTM>();
  if (same(Predictor::kTemporalParallelogram)) return code_frame.template operator()<true, true, kTP, kTP, kTP>();
  if (weighted && needs.reference) {
    return code_frame.template operator()<true, true, kWeighted, kWeighted, kWeighted>();
  }
  if (weighted && needs.values) return code_frame.template operator()<true, false, kWeighted, kWeighted, kWeighted>();
  if (!needs.values) return code_frame.template operator()<false, false, kRuntime, kRuntime, kRuntime>();
  if (needs.reference) return code_frame.template operator()<true, true, kRuntime, kRuntime, kRuntime>();
  return code_frame.template operator()<true, false, kRuntime, kRuntime, kRuntime>();
}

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
    if (!code_predictors(coder, *ctx, f, ref, k, chosen)) return false;
    // The positions of the frame: a loop per combination of neighbour sums
    // and, for the common combinations of predictors, per predictors, so
    // that the inner loop tests neither (dispatch()).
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
            pred[0] = predict_axis(P0 == kRuntime ? chosen[0] : static_cast<Predictor>(P0), 0, sums, count, cur, ref, t,
                                   j, lf);
            pred[1] = predict_axis(P1 == kRuntime ? chosen[1] : static_cast<Predictor>(P1), 1, sums, count, cur, ref, t,
                                   j, lf);
            pred[2] = predict_axis(P2 == kRuntime ? chosen[2] : static_cast<Predictor>(P2), 2, sums, count, cur, ref, t,
                                   j, lf);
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
              return fail(coder, [&] { return StreamFault{"a residual beyond 2^30", int64_t(k), g.order[j], axis}; });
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
        if (out_of_range) {
          return fail(coder, [&] { return StreamFault{"a value beyond +-2^30", int64_t(k), g.order[j], -1}; });
        }
      }
      return true;
    };
    if (!dispatch(chosen, weighted, code_frame)) return false;
    if constexpr (Coder::kDecoding) scatter(cur, g, f.values);
    std::swap(buf.cur, buf.prev);
    std::swap(res, prev_res);
    std::swap(mag3, prev_mag3);
    have_prev = true;
  }
  return true;
}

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
std::vector<uint8_t> encode_first_axis(const int32_t* cur, Predictor predictor, const CodingGraph& g) {
  // code_stream() for one LF frame without a reference whose other two axes
  // are zero with predictor kPrevious: their residuals are zero, their
  // neighbour sums zero (contexts: bucket 0, no temporal, no sign), and a
  // vertex with a nonzero residual has it on the first axis.
  const uint32_t n = static_cast<uint32_t>(g.order.size());
  Encoding e;
  auto ctx = std::make_unique<Contexts>();
  const uint32_t ids[3] = {static_cast<uint32_t>(predictor), static_cast<uint32_t>(Predictor::kPrevious),
                           static_cast<uint32_t>(Predictor::kPrevious)};
  for (int axis = 0; axis < 3; ++axis) {
    uint32_t id = ids[axis];
    e.symbol(ctx->predictor[static_cast<size_t>(axis)], id);
  }
  const Predictor chosen[3] = {predictor, Predictor::kPrevious, Predictor::kPrevious};
  const bool values = Needs(chosen).values;
  std::vector<int32_t> res(n, 0);
  std::vector<uint32_t> mag(n, 0);
  for (uint32_t j = 0; j < n; ++j) {
    const uint32_t* nb = g.neighbours.data() + g.offsets[j];
    const uint32_t count = g.offsets[j + 1] - g.offsets[j];
    NeighbourSums sums;
    if (values) {
      sum_neighbours<true, false, true>(nb, count, cur, nullptr, mag.data(), sums);
    } else {
      sum_neighbours<false, false, true>(nb, count, cur, nullptr, mag.data(), sums);
    }
    const uint32_t total = count == 0 && j > 0 ? mag[j - 1] : sums.total;
    const int64_t pred = predict_axis(predictor, 0, sums, count, cur, nullptr, g.parallelogram[j], j, true);
    const int64_t r = (value_at(cur, j, 0) - pred) / kFractionOne;
    int any = r != 0;
    e.bit(ctx->vertex_zero[static_cast<size_t>(bucket(twice_mean_of(total, std::max(count, 1u))))][0], any);
    if (any) {
      uint32_t sum = 0;
      int64_t signed_sum = 0;
      if (count) {
        for (uint32_t i = 0; i < count; ++i) sum += magnitude(res[nb[i]]), signed_sum += res[nb[i]];
      } else if (j > 0) {
        sum = magnitude(res[j - 1]), signed_sum = res[j - 1];
      }
      const int b = bucket(twice_mean_of(sum, std::max(count, 1u)));
      const int sign = signed_sum == 0 ? 0 : (signed_sum > 0 ? 1 : 2);
      int nonzero = 1, negative = r < 0, zero = 0;
      e.bit(ctx->zero[0][static_cast<size_t>(b)][0][0], nonzero);
      e.bit(ctx->sign[0][static_cast<size_t>(sign)], negative);
      uint32_t m1 = static_cast<uint32_t>(std::llabs(r)) - 1;
      e.mag(ctx->mag[0][static_cast<size_t>(std::min(b, 3))], m1);
      e.bit(ctx->zero[1][0][0][1], zero);
      e.bit(ctx->zero[2][0][0][1], zero);
    }
    mag[j] = any ? std::min<uint32_t>(magnitude(r), 1u << 16) : 0;
    res[j] = static_cast<int32_t>(r);
  }
  return e.enc.finish();
}

std::vector<uint8_t> encode_spatial(std::span<const SpatialFrame> frames, const CodingGraph& graph, bool lf) {
  Encoding e;
  SpatialScratch scratch;
  code_stream(e, frames, graph, lf, scratch);
  return e.enc.finish();
}

StreamFault diagnose_spatial(std::span<const uint8_t> bytes, std::span<const SpatialFrame> frames,
                             const CodingGraph& graph, bool lf) {
  Diagnosing d{{RangeDecoder(bytes)}, {}};
  SpatialScratch scratch;
  if (!code_stream(d, frames, graph, lf, scratch)) return d.fault;
  return end_fault(d.dec, bytes.size());
}

bool decode_spatial(std::span<const uint8_t> bytes, std::span<const SpatialFrame> frames, const CodingGraph& graph,
                    bool lf, SpatialScratch* scratch) {
  Decoding d{RangeDecoder(bytes)};
  SpatialScratch own;
  return code_stream(d, frames, graph, lf, scratch ? *scratch : own) && d.dec.finished_exactly();
}

}  // namespace meshseq::codec
