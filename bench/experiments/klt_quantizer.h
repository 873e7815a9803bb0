// The DPCM quantization of spatial frames for the KLT probe: the codec's
// own (codec::spatial_quantize, dead zone 0.12), or the same DPCM with the
// codec's predictor choice and another rule for each value: a different
// dead zone, or the rate-distortion optimised choice between the rounded
// residual and the one nearer zero (RDOQ), with rates estimated from adaptive
// counts in the coder's contexts. The values stay on the grid around their
// prediction, so codec::encode_spatial codes them unchanged.
#pragma once

#include <span>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/spatial_coder.h"

namespace meshseq::experiments {

struct QuantizerOptions {
  bool codec = true;        // codec::spatial_quantize as it is
  double dead_zone = 0.12;  // extra zone around zero, in steps (codec: 0.12)
  bool rdoq = false;        // choose each residual by D + mu R
  double mu = 0.1155;       // Lagrangian in step^2 per bit (ln 2 / 6 at high rate)
};

void quantize_frames(std::span<const codec::SpatialFrame> frames, const codec::CodingGraph& g, bool lf,
                     const QuantizerOptions& o);

}  // namespace meshseq::experiments
