// Method::kToumaGotsman: Touma-Gotsman valence coding of any triangle list.
// See tg_conquest.h for the conquest, manifold_cut.h for how non-manifold
// input is made traversable, docs/CONNECTIVITY.md for the bitstream.
//
// Decoded faces: the same set as the input (duplicates as many times,
// degenerate faces too), each with its orientation, possibly rotated
// (b, c, a). Face order is not kept: faces come in traversal order, then the
// degenerate and duplicate faces in input order.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/connectivity/connectivity_coder.h"

namespace meshseq::connectivity {

// What the encoder met and spent (for benchmarks, tests and reports).
struct TgStats {
  size_t components = 0;
  size_t adds = 0;
  size_t splits = 0;
  size_t merges = 0;
  size_t dummy_vertices = 0;
  size_t copied_vertices = 0;
  size_t isolated_vertices = 0;
  size_t extra_faces = 0;
  size_t cut_half_edges = 0;
  uint64_t walk_steps = 0;  // list walks of splits and merges (see ActiveLists)
  size_t header_bytes = 0;  // method byte and header fields
  size_t symbol_bytes = 0;  // the range-coded traversal
  size_t permutation_bytes = 0;
};

// The whole chunk, method byte first. `c` must be valid. kLimitExceeded
// when the mesh is too large for 32-bit corners or its traversal would walk
// the active lists beyond the budget the decoder allows (see
// ActiveLists::set_walk_budget); encode() then falls back to kIndexDelta.
StatusOr<Encoded> encode_touma_gotsman(const Connectivity& c, bool keep_vertex_order, TgStats* stats = nullptr);

// `payload` excludes the method byte.
StatusOr<Decoded> decode_touma_gotsman(std::span<const uint8_t> payload, uint32_t vertex_count,
                                       const DecodeLimits& limits);

}  // namespace meshseq::connectivity
