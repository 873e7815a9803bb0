// Connectivity coding: the face list, once per file.
//
// The encoded bytes are self-describing: the first byte names the method,
// so decoders pick the right one and old files stay readable. The decoded
// connectivity has the input's vertex order unless the encoder was asked to
// drop the permutation; in that case `decoded_to_input` tells the geometry
// coder how vertices were renumbered, so it can reorder every frame the same
// way. docs/CONNECTIVITY.md describes the methods and their bitstreams.
//
// What comes back: the input's faces as a multiset, each with its
// orientation (kToumaGotsman may rotate a face to (b, c, a), never flip it),
// including duplicate and degenerate faces. kIndexDelta keeps face order;
// kToumaGotsman does not (faces come in traversal order, then the degenerate
// and duplicate ones in input order).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/core/sequence.h"
#include "meshseq/core/status.h"

namespace meshseq::connectivity {

enum class Method : uint8_t {
  // Interim lossless coder: face count, then each index as the difference
  // from the previous index, adaptive Exp-Golomb coded. Any triangle list.
  kIndexDelta = 0,
  // Touma-Gotsman valence coder (paper reference [11]), lossless on any
  // triangle list: non-manifold input is cut into manifold pieces and glued
  // back (see manifold_cut.h). The default.
  kToumaGotsman = 1,
};

struct EncodeOptions {
  // kToumaGotsman falls back to kIndexDelta for the (unrealistic) meshes it
  // cannot take: more than 2^28 faces, or a traversal beyond the decoder's
  // walk budget. The first byte of Encoded::bytes says which was used.
  Method method = Method::kToumaGotsman;
  // Keep the input vertex order (transmit the permutation). When false the
  // decoder's vertices come in the coder's order (see decoded_to_input).
  bool keep_vertex_order = true;
};

struct Encoded {
  std::vector<uint8_t> bytes;
  // Accounting for `info`: bytes of the connectivity symbols alone, and of
  // the vertex permutation that restores the input order (sum = bytes.size()).
  size_t symbol_bytes = 0;
  size_t permutation_bytes = 0;
  // decoded_to_input[d] = input index of the decoder's vertex d; empty when
  // the decoder's order equals the input order.
  std::vector<uint32_t> decoded_to_input;
};

// Limits the decoder enforces before allocating (documented in docs/FORMAT.md;
// docs/CONNECTIVITY.md lists what the Touma-Gotsman decoder checks).
struct DecodeLimits {
  uint32_t max_vertices = 1u << 26;
  uint32_t max_triangles = 1u << 27;
};

struct Decoded {
  Connectivity connectivity;
  // The order in which the decoder's traversal visited the vertices, a
  // permutation of 0..V-1 in the decoded numbering (empty for coders without
  // a traversal): with the vertex order kept, traversal_order[k] is the
  // input index of the k-th vertex visited; without, it is k. Vertices in no
  // traversed face come last. Both sides know it, so the geometry coder may
  // use it as its coding order.
  std::vector<uint32_t> traversal_order;
  // Bytes of the input that restore the vertex order (for `info`).
  size_t permutation_bytes = 0;
};

StatusOr<Encoded> encode(const Connectivity& connectivity, const EncodeOptions& options = {});

// Decodes bytes made by encode(); safe for untrusted bytes. Corrupt or
// truncated input gives a kCorrupt/kTruncated status naming the place (face,
// byte offset), counts beyond `limits` kLimitExceeded, an unknown method or
// flag kUnsupported; never an index out of range, and time linear in the
// output. `vertex_count` is what the container's header says.
StatusOr<Decoded> decode(std::span<const uint8_t> bytes, uint32_t vertex_count, const DecodeLimits& limits = {});

}  // namespace meshseq::connectivity
