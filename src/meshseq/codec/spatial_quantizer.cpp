#include "meshseq/codec/spatial_quantizer.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>

#include "meshseq/codec/quantization.h"
#include "meshseq/codec/spatial_prediction.h"

namespace meshseq::codec {
namespace {

using namespace spatial;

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
// extra error is small (docs/DECISIONS.md, "Dead zone").
constexpr double kDeadZone = 0.12;

// The value on the fixed-point grid around `pred` nearest x (the dead zone
// taken off |x - pred|), within the decoder's range.
inline int32_t quantize_around(double x, int64_t pred) {
  // Round |e| - kDeadZone half up, by truncation (no libm call).
  const double e = (x - static_cast<double>(pred)) / kFractionOne;
  const double magnitude_rounded = std::max(0.0, std::abs(e) + 0.5 - kDeadZone);
  int64_t r = static_cast<int64_t>(std::min(magnitude_rounded, 4.0e9));
  if (e < 0) r = -r;
  int64_t v = pred + r * kFractionOne;
  if (v > kMaxSpatialValue) v = pred + (kMaxSpatialValue - pred) / kFractionOne * kFractionOne;
  if (v < -kMaxSpatialValue) v = pred - (kMaxSpatialValue + pred) / kFractionOne * kFractionOne;
  return static_cast<int32_t>(v);
}

// x on the fixed-point grid of `step`, unquantized, and its nearest grid
// value within the decoder's range.
inline double on_grid(float x, float step) { return static_cast<double>(x) * kFractionOne / static_cast<double>(step); }
inline int32_t nearest_on_grid(double x) {
  const double clamped = std::clamp(x, -static_cast<double>(kMaxSpatialValue), static_cast<double>(kMaxSpatialValue));
  return static_cast<int32_t>(clamped >= 0 ? clamped + 0.5 : clamped - 0.5);
}

// The candidate of least cost (the first of equal ones); temporal ones only
// with a reference.
template <typename Cost>
Predictor cheapest(std::span<const Predictor> candidates, bool reference, Cost cost) {
  uint64_t best = UINT64_MAX;
  Predictor choice = candidates.front();
  for (Predictor p : candidates) {
    if (is_temporal(p) && !reference) continue;
    if (cost(p) < best) best = cost(p), choice = p;
  }
  return choice;
}

}  // namespace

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
        x[3 * j + a] = on_grid(f.input[3 * size_t{g.order[j]} + a], f.step[a]);
        approx[3 * j + a] = nearest_on_grid(x[3 * j + a]);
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
      const Predictor choice =
          cheapest(candidates, ref != nullptr, [&](Predictor p) { return cost[static_cast<size_t>(p)][axis]; });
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
        cur[3 * size_t{j} + static_cast<size_t>(axis)] =
            quantize_around(x[3 * size_t{j} + static_cast<size_t>(axis)], preds[axis]);
      }
    }
    scatter(cur, g, f.values);
    std::swap(buf.cur, buf.prev);
    approx_prev = approx;
  }
}

Predictor spatial_quantize_first_axis(std::span<const float> input, float step, const CodingGraph& g, int32_t* cur) {
  const uint32_t n = static_cast<uint32_t>(g.order.size());
  std::vector<double> x(n);
  std::vector<int32_t> approx(3 * size_t{n}, 0);
  for (uint32_t j = 0; j < n; ++j) {
    x[j] = on_grid(input[g.order[j]], step);
    approx[3 * size_t{j}] = nearest_on_grid(x[j]);
  }
  // The first axis's predictor, as spatial_quantize() chooses it (an LF
  // frame without a reference: no temporal candidate).
  uint64_t cost[kPredictorCount] = {};
  for (uint32_t j = 0; j < n; j += 4) {
    const uint32_t* nb = g.neighbours.data() + g.offsets[j];
    const uint32_t count = g.offsets[j + 1] - g.offsets[j];
    NeighbourSums sums;
    sum_neighbours<true, false, false>(nb, count, approx.data(), nullptr, nullptr, sums);
    for (Predictor p : kLfCandidates) {
      if (is_temporal(p)) continue;
      const int64_t pred = predict_axis(p, 0, sums, count, approx.data(), nullptr, g.parallelogram[j], j, true);
      cost[static_cast<size_t>(p)] += residual_cost((value_at(approx.data(), j, 0) - pred) / kFractionOne);
    }
  }
  const Predictor choice = cheapest(kLfCandidates, false, [&](Predictor p) { return cost[static_cast<size_t>(p)]; });
  // DPCM as spatial_quantize()'s, the first axis only (predict3()'s first
  // prediction, with the neighbour sums it needs). On the zeros of the other
  // two every candidate costs the same, and the first, kPrevious, is theirs.
  const Predictor chosen[3] = {choice, kLfCandidates[0], kLfCandidates[0]};
  const bool values = Needs(chosen).values;
  std::fill(cur, cur + 3 * size_t{n}, 0);
  for (uint32_t j = 0; j < n; ++j) {
    const uint32_t* nb = g.neighbours.data() + g.offsets[j];
    const uint32_t count = g.offsets[j + 1] - g.offsets[j];
    NeighbourSums sums;
    if (values) sum_neighbours<true, false, false>(nb, count, cur, nullptr, nullptr, sums);
    const int64_t pred = predict_axis(choice, 0, sums, count, cur, nullptr, g.parallelogram[j], j, true);
    cur[3 * size_t{j}] = quantize_around(x[j], pred);
  }
  return choice;
}

}  // namespace meshseq::codec
