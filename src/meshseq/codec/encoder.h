// The encoder: reads frames in order from a FrameSource, one GOF (plus its
// look-ahead frame) at a time, and writes the .msq container as it goes, so
// memory depends on the GOF size, not on the length of the sequence. The
// public entry points (meshseq::encode, meshseq::encode_file) call it.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "meshseq/codec/compensation.h"
#include "meshseq/codec/format/container.h"
#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/core/sequence.h"
#include "meshseq/meshseq.h"

namespace meshseq::codec {

// The public options plus coding choices for experiments, benchmarks and
// the fuzz targets (each unset: the profile's choice).
struct EncoderOptions : EncodeOptions {
  // How the look-ahead frame's vector is sent (compensation.h); unset:
  // kLastFrame, eq. 2/4 of the paper.
  std::optional<LookaheadReference> lookahead;
  // Four-tap temporal prediction (gof_layout.h); default: on except for
  // --profile paper.
  std::optional<bool> cubic;
  // Code the vertices in the connectivity traversal's order (default: on
  // except for --profile paper, which codes the paper's index order).
  std::optional<bool> traversal_order;
  connectivity::Method connectivity_method = connectivity::Method::kToumaGotsman;
};

// Encodes `source` into `out`. When `reconstruction` is given, the decoded
// frames (bit-identical to what decoding the output gives) are written to it
// in order and it is finished.
StatusOr<EncodeResult> encode_stream(FrameSource& source, ByteSink& out, const EncoderOptions& options,
                                     FrameSink* reconstruction = nullptr);

// Encodes into memory (`*bytes` replaced).
StatusOr<EncodeResult> encode_memory(FrameSource& source, std::vector<uint8_t>* bytes, const EncoderOptions& options,
                                     FrameSink* reconstruction = nullptr);

}  // namespace meshseq::codec
