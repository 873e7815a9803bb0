// The default profile's quantizer (encoder only): for each frame of a
// stream it chooses the spatial predictor of each axis on the unquantized
// values, then quantizes every value by DPCM around its prediction from the
// values already quantized, as the decoder will have them (spatial_coder.h
// codes the integer residuals). Residuals within 0.5 + kDeadZone steps of
// the prediction are quantized to zero.
#pragma once

#include <span>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/spatial_coder.h"

namespace meshseq::codec {

// Chooses the predictors and quantizes the frames in order (each frame's
// values become the decoder's).
void spatial_quantize(std::span<const SpatialFrame> frames, const CodingGraph& graph, bool lf);

// spatial_quantize() of one LF frame without a reference whose first axis is
// `x` (one value per vertex, vertex order, at `step`) and whose other two are
// zero, in a third of its time (the KLT encoder's cost of one component
// alone): the frame in position layout into `cur` (3 values per position,
// the other two axes zero, as theirs stay), and the first axis's predictor
// (the other two get kPrevious). Equal to spatial_quantize()
// (spatial_coder_test.cpp).
Predictor spatial_quantize_first_axis(std::span<const float> x, float step, const CodingGraph& graph, int32_t* cur);

}  // namespace meshseq::codec
