// Cuts any triangle list into closed, oriented 2-manifold pieces that the
// Touma-Gotsman conquest can traverse, and records what the decoder needs to
// glue the result back into the input (encoder side).
//
// 1. Degenerate faces (a repeated index) and exact duplicates of an earlier
//    face (the same oriented triangle, up to rotation) are set aside as
//    "extra" faces, coded as plain index triples after the traversal.
// 2. Two faces are glued along an edge only when one holds the half-edge
//    a->b and the other b->a and no third face uses that edge in either
//    direction. Every other edge (non-manifold edges, edges between faces of
//    inconsistent orientation) is cut: it becomes boundary on each side.
// 3. The faces around an input vertex then form one or more fans; each fan
//    is a vertex of the manifold. A vertex with several fans (a non-manifold
//    vertex, or one that step 2 cut) is split into copies, and the decoder
//    is told which earlier vertex each copy is.
// 4. Each boundary loop is closed by a dummy vertex and a fan of dummy faces
//    (Touma-Gotsman's treatment of boundaries); the decoder drops them.
#pragma once

#include <cstdint>
#include <vector>

#include "meshseq/connectivity/corner_table.h"
#include "meshseq/core/sequence.h"
#include "meshseq/core/status.h"

namespace meshseq::connectivity {

// The input (or output) vertex of a dummy vertex: none. Shared by the cut,
// the Touma-Gotsman encoder and its decoder.
inline constexpr uint32_t kDummyVertex = 0xFFFFFFFFu;

struct ClosedManifold {
  // Faces 0..real_face_count-1 are the kept input faces in input order, then
  // the dummy faces. Every corner has an opposite.
  CornerTable table;
  size_t real_face_count = 0;
  // Input vertex of each manifold vertex (kDummyVertex for dummies).
  IndexVector<VertexIndex, uint32_t> input_vertex;
  // Number of faces around each manifold vertex (its valence).
  IndexVector<VertexIndex, uint32_t> valence;
  // Input face indices not in the manifold (degenerate, duplicates), in order.
  std::vector<uint32_t> extra_faces;

  // Statistics (for reports and tests).
  size_t dummy_vertices = 0;   // = boundary loops
  size_t copied_vertices = 0;  // manifold vertices beyond the first fan of an input vertex
  size_t cut_half_edges = 0;   // half-edges left unglued by step 2 among those with a twin
  size_t boundary_half_edges = 0;
};

// `c` must be valid (indices < vertex_count). LimitExceeded when it is too
// large for 32-bit corner indices.
StatusOr<ClosedManifold> cut_into_closed_manifold(const Connectivity& c);

}  // namespace meshseq::connectivity
