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

}  // namespace meshseq::codec
