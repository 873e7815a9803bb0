// The vertex permutation that restores the input order after a traversal
// coder renumbered the vertices. Both sides know the decoded connectivity
// (in traversal numbering) before the permutation is coded, so it can serve
// as context.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/core/sequence.h"
#include "meshseq/core/status.h"

namespace meshseq::connectivity {

// decoded_to_input[d] = input index of decoded vertex d; a permutation of
// 0..V-1 with V = decoded.vertex_count.
std::vector<uint8_t> encode_permutation(std::span<const uint32_t> decoded_to_input, const Connectivity& decoded);

// Safe for untrusted bytes: the result is a permutation of
// 0..decoded.vertex_count-1 or an error; the stream must be consumed exactly.
StatusOr<std::vector<uint32_t>> decode_permutation(std::span<const uint8_t> bytes, const Connectivity& decoded);

}  // namespace meshseq::connectivity
