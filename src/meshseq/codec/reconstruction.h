// The synthesis of a GOF from its decoded values: dequantization, the
// inverse temporal lifting and the inverse geometry compensation. The decoder
// runs it, and the encoder runs the same code to know exactly what the
// decoder will have (its error, and the next GOF's frame 0).
#pragma once

#include <cstdint>
#include <span>

#include "meshseq/codec/gof_coder.h"
#include "meshseq/codec/gof_layout.h"

namespace meshseq::codec {

// Reconstructs the GOF's frames into `out` ((frames + 1) x 3V floats):
// frames 0..frames-1 are the decoded positions; frame `frames` (with a
// look-ahead) the decoded first frame of the next GOF. `first_frame` is the
// decoded frame 0 (the previous chunk's look-ahead), empty for GOF 0.
// `shift`: value_shift() of the file.
void reconstruct_gof(const GofLayout& layout, const GofPayload& gof, int shift, std::span<const uint8_t> labels,
                     std::span<const float> first_frame, std::span<float> out);

}  // namespace meshseq::codec
