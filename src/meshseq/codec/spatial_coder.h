// The default profile's coder of coefficients (beyond the paper, which
// codes the LF as differences of consecutive vertex indices and each HF
// coefficient on its own): every value is predicted from values already
// decoded over the mesh, and only the integer residual of its DPCM
// quantization (spatial_quantizer.h) is coded.
//
// Vertices are coded in the order of coding_graph.h. For each frame, vertex
// (in coding order) and axis the prediction p comes from the decoded
// neighbours; the decoder reconstructs p + r step. Values are kept in fixed
// point, 1/16 of a step (quantization.h), so every operation is an integer
// one that encoder, decoder and WASM agree on bit for bit.
//
// Predictors (chosen by the encoder per frame and axis, and sent as one
// symbol each; spatial_prediction.h computes them):
//   kZero             p = 0
//   kPrevious         the previous vertex in coding order (the paper's LF rule)
//   kMean             the mean of the vertex's coded neighbours
//   kParallelogram    a + b - c over a coded neighbouring triangle pair
//   kMeanParallelogram  the mean of the two above
//   kTemporalMean / kTemporalParallelogram  the same vertex in the previous
//                     frame of the stream plus the spatial prediction of the
//                     change since then. The LF stream's first frame refers
//                     to frame 0 of the GOF (the previous chunk's look-ahead):
//                     the LF frames form one prediction chain through the
//                     file, so a seek decodes the LF streams of the chunks
//                     before it (one or two frames each) and nothing else.
// Where a predictor lacks its neighbours it falls back: parallelogram to
// mean, mean to the previous vertex (LF) or zero (HF).
//
// Residuals are coded per vertex: an all-zero flag for the vertex, then per
// axis a zero flag, a sign and an Exp-Golomb magnitude. Contexts come from
// the residual magnitudes of the coded neighbours on the same axis (their
// mean, in 8 buckets), the same vertex's residual in the previous frame of
// the stream (3 classes), and for the sign, the sign of the neighbours'
// residual sum.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/quantization.h"
#include "meshseq/codec/stream_fault.h"

namespace meshseq::codec {

enum class Predictor : uint8_t {
  kZero = 0,
  kPrevious = 1,
  kMean = 2,
  kParallelogram = 3,
  kMeanParallelogram = 4,
  kTemporalMean = 5,
  kTemporalParallelogram = 6,
};
inline constexpr uint32_t kPredictorCount = 7;
using Predictors = std::array<uint8_t, 3>;

// One frame of a stream (the LF frames of a chunk, or the HF frames of one
// level, in order).
struct SpatialFrame {
  int32_t* values = nullptr;     // fixed point, 1/16 step, vertex layout (3 per vertex)
  const int32_t* ref = nullptr;  // the previous frame of the stream on the same grid, or null
  Predictors* predictors = nullptr;
  // Encoder only: what to quantize, and the steps (x y z).
  const float* input = nullptr;
  std::array<float, 3> step{};
};

// Codes quantized frames (their values and predictors) / decodes them.
// Decoding fails (false) on corrupt or truncated data, never reads out of
// bounds, and yields values within +-kMaxSpatialValue.
// `scratch`: working buffers kept from one stream to the next (the
// decoder's pipeline keeps a few: allocating and clearing them per stream
// costs page faults), or null for buffers of this call's own.
struct SpatialScratch {
  std::vector<int32_t> cur, prev, first_ref, res, prev_res;
  std::vector<uint32_t> mag3, prev_mag3;
};
std::vector<uint8_t> encode_spatial(std::span<const SpatialFrame> frames, const CodingGraph& graph, bool lf);
// encode_spatial() of one LF frame without a reference, `cur` in position
// layout (3 values per position) with its second and third axes zero and
// their predictor kPrevious (spatial_quantize_first_axis() makes such
// frames): the same bytes, in a fraction of the time.
std::vector<uint8_t> encode_first_axis(const int32_t* cur, Predictor predictor, const CodingGraph& graph);
bool decode_spatial(std::span<const uint8_t> bytes, std::span<const SpatialFrame> frames, const CodingGraph& graph,
                    bool lf, SpatialScratch* scratch = nullptr);
// Why and where decode_spatial() failed on `bytes` (it decodes them again;
// the frames' values are overwritten).
StreamFault diagnose_spatial(std::span<const uint8_t> bytes, std::span<const SpatialFrame> frames,
                             const CodingGraph& graph, bool lf);

// The prediction (fixed point) of position j on `axis`; `ref` may be null
// for the non-temporal predictors. Exposed for the tests.
int64_t predict_value(Predictor p, const int32_t* cur, const int32_t* ref, const CodingGraph& graph, uint32_t j,
                      int axis, bool lf);

}  // namespace meshseq::codec
