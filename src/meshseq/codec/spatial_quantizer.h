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

}  // namespace meshseq::codec
