// The order in which vertices are coded, and each vertex's already-coded
// neighbours, derived from the connectivity both sides know (so nothing is
// transmitted). The default profile's spatial prediction (spatial_coder.h)
// predicts a vertex's value from these neighbours.
//
// Order: breadth-first over the vertex graph of the triangles, each
// connected component from its lowest-numbered unvisited vertex, neighbours
// in increasing index; vertices in no triangle come in index order where the
// scan meets them. Breadth-first keeps most of a vertex's neighbours coded
// before it and fits meshes in any input order.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/format/container.h"
#include "meshseq/core/sequence.h"

namespace meshseq::codec {

struct CodingGraph {
  std::vector<uint32_t> order;     // coding position -> vertex
  std::vector<uint32_t> position;  // vertex -> coding position
  // Causal neighbours in CSR form: positions < j adjacent to position j are
  // neighbours[offsets[j] .. offsets[j + 1]), in increasing position.
  std::vector<uint32_t> offsets;
  std::vector<uint32_t> neighbours;
  // A parallelogram for position j: positions (a, b, c), all < j, with
  // triangles (j, a, b) and (a, b, c): the prediction is a + b - c. a = -1
  // where the vertex has none.
  std::vector<std::array<int32_t, 3>> parallelogram;

  std::span<const uint32_t> causal(uint32_t j) const {
    return std::span<const uint32_t>(neighbours).subspan(offsets[j], offsets[j + 1] - offsets[j]);
  }
};

// Index order, no neighbours (the paper's coder: differences between
// consecutive vertex indices).
CodingGraph make_index_graph(uint32_t vertex_count);

// Breadth-first order over `c` (which must be valid) with causal neighbours
// and parallelograms.
CodingGraph make_breadth_first_graph(const Connectivity& c);

// The same for a given order (a permutation of the vertices), e.g. the
// Touma-Gotsman traversal's.
CodingGraph make_graph_in_order(const Connectivity& c, std::span<const uint32_t> order);

// The coding graph of a file. Order: the connectivity coder's traversal when
// the header says so (and the coder has one), else the vertex index order
// (paper profile) or breadth-first over the connectivity (default profile).
// The default profile adds the causal neighbours its spatial coder predicts
// from. `traversal`: Decoded::traversal_order of the decoded connectivity.
CodingGraph coding_graph_for(const FileHeader& header, const Connectivity& connectivity,
                             std::span<const uint32_t> traversal);

}  // namespace meshseq::codec
