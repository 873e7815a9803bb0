#include "meshseq/codec/coding_graph.h"

#include <algorithm>
#include <numeric>

namespace meshseq::codec {
namespace {

// Vertex adjacency in CSR form (deduplicated, increasing, no self loops).
void adjacency(const Connectivity& c, std::vector<uint32_t>* offsets, std::vector<uint32_t>* adj) {
  const uint32_t n = c.vertex_count;
  std::vector<uint32_t> degree(n + 1, 0);
  for (const Triangle& t : c.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] != t[(k + 1) % 3]) ++degree[t[k]], ++degree[t[(k + 1) % 3]];
    }
  }
  offsets->assign(n + 1, 0);
  for (uint32_t v = 0; v < n; ++v) (*offsets)[v + 1] = (*offsets)[v] + degree[v];
  adj->assign((*offsets)[n], 0);
  std::vector<uint32_t> fill(offsets->begin(), offsets->end() - 1);
  for (const Triangle& t : c.triangles) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a != b) (*adj)[fill[a]++] = b, (*adj)[fill[b]++] = a;
    }
  }
  // Sort and deduplicate each list in place, then compact.
  uint32_t out = 0;
  std::vector<uint32_t> new_offsets(n + 1, 0);
  for (uint32_t v = 0; v < n; ++v) {
    auto first = adj->begin() + (*offsets)[v], last = adj->begin() + (*offsets)[v + 1];
    std::sort(first, last);
    last = std::unique(first, last);
    for (auto it = first; it != last; ++it) (*adj)[out++] = *it;
    new_offsets[v + 1] = out;
  }
  adj->resize(out);
  *offsets = std::move(new_offsets);
}

}  // namespace

CodingGraph make_index_graph(uint32_t vertex_count) {
  CodingGraph g;
  g.order.resize(vertex_count);
  std::iota(g.order.begin(), g.order.end(), 0u);
  g.position = g.order;
  g.offsets.assign(size_t{vertex_count} + 1, 0);
  g.parallelogram.assign(vertex_count, {-1, -1, -1});
  return g;
}

CodingGraph make_graph_in_order(const Connectivity& c, std::span<const uint32_t> order) {
  // Renumbered by coding position, then the same two steps as a decoder's.
  std::vector<uint32_t> position(c.vertex_count, 0);
  for (uint32_t j = 0; j < order.size(); ++j) position[order[j]] = j;
  Connectivity by_position;
  by_position.vertex_count = c.vertex_count;
  by_position.triangles = c.triangles;
  for (Triangle& t : by_position.triangles) {
    for (uint32_t& v : t) v = position[v];
  }
  return finish_graph(make_graph_in_positions(by_position), order);
}

CodingGraph make_breadth_first_graph(const Connectivity& c) {
  const uint32_t n = c.vertex_count;
  std::vector<uint32_t> off, adj;
  adjacency(c, &off, &adj);
  std::vector<uint32_t> order, position(n, UINT32_MAX);
  order.reserve(n);
  std::vector<uint32_t> queue;
  queue.reserve(n);
  for (uint32_t s = 0; s < n; ++s) {
    if (position[s] != UINT32_MAX) continue;
    position[s] = static_cast<uint32_t>(order.size());
    order.push_back(s);
    queue.assign(1, s);
    for (size_t head = 0; head < queue.size(); ++head) {
      const uint32_t v = queue[head];
      for (uint32_t k = off[v]; k < off[v + 1]; ++k) {
        const uint32_t w = adj[k];
        if (position[w] != UINT32_MAX) continue;
        position[w] = static_cast<uint32_t>(order.size());
        order.push_back(w);
        queue.push_back(w);
      }
    }
  }
  return make_graph_in_order(c, order);
}

PartialCodingGraph make_graph_in_positions(const Connectivity& c) {
  const uint32_t n = c.vertex_count;
  PartialCodingGraph partial;
  CodingGraph& g = partial.graph;
  std::vector<uint32_t> off, adj;
  adjacency(c, &off, &adj);
  // Causal neighbours: the adjacent positions below j (adjacency lists are
  // increasing, so these are too).
  g.offsets.assign(size_t{n} + 1, 0);
  for (uint32_t j = 0; j < n; ++j) {
    uint32_t count = 0;
    for (uint32_t k = off[j]; k < off[j + 1]; ++k) count += adj[k] < j;
    g.offsets[j + 1] = g.offsets[j] + count;
  }
  g.neighbours.resize(g.offsets[n]);
  for (uint32_t j = 0; j < n; ++j) {
    uint32_t* out = g.neighbours.data() + g.offsets[j];
    for (uint32_t k = off[j]; k < off[j + 1]; ++k) {
      if (adj[k] < j) *out++ = adj[k];
    }
  }
  // Parallelograms: for each triangle (v, a, b) with a and b coded before v,
  // the vertex w across edge (a, b) in another triangle, coded before v: the
  // first triangle in triangle order that has one, and of its edge's other
  // triangles the w of lowest input index (deterministic; where several
  // differ, finish_graph() picks it once the order is known). The triangles
  // of each vertex in CSR form find an edge's triangles without sorting.
  std::vector<uint32_t> face_offsets(size_t{n} + 1, 0), faces(c.triangles.size() * 3);
  for (const Triangle& t : c.triangles) {
    for (uint32_t v : t) ++face_offsets[v + 1];
  }
  for (uint32_t v = 0; v < n; ++v) face_offsets[v + 1] += face_offsets[v];
  {
    std::vector<uint32_t> fill(face_offsets.begin(), face_offsets.end() - 1);
    for (uint32_t f = 0; f < c.triangles.size(); ++f) {
      for (uint32_t v : c.triangles[f]) faces[fill[v]++] = f;
    }
  }
  g.parallelogram.assign(n, {-1, -1, -1});
  std::vector<uint32_t> candidates;
  for (const Triangle& t : c.triangles) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = t[k], a = t[(k + 1) % 3], b = t[(k + 2) % 3];
      if (g.parallelogram[v][0] >= 0 || a >= v || b >= v || a == b) continue;
      candidates.clear();
      for (uint32_t i = face_offsets[a]; i < face_offsets[a + 1]; ++i) {
        const Triangle& u = c.triangles[faces[i]];
        // Each occurrence of edge (a, b) in u gives the vertex opposite it.
        for (int e = 0; e < 3; ++e) {
          const uint32_t p = u[e], q = u[(e + 1) % 3];
          if (!((p == a && q == b) || (p == b && q == a))) continue;
          const uint32_t w = u[(e + 2) % 3];
          if (w != a && w != b && w < v) candidates.push_back(w);
        }
      }
      if (candidates.empty()) continue;
      std::sort(candidates.begin(), candidates.end());
      candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
      g.parallelogram[v] = {static_cast<int32_t>(a), static_cast<int32_t>(b), static_cast<int32_t>(candidates[0])};
      if (candidates.size() > 1) {
        partial.tie_positions.push_back(v);
        partial.tie_candidates.insert(partial.tie_candidates.end(), candidates.begin(), candidates.end());
        partial.tie_offsets.push_back(static_cast<uint32_t>(partial.tie_candidates.size()));
      }
    }
  }
  return partial;
}

CodingGraph finish_graph(PartialCodingGraph partial, std::span<const uint32_t> order) {
  CodingGraph g = std::move(partial.graph);
  g.order.assign(order.begin(), order.end());
  g.position.assign(order.size(), 0);
  for (uint32_t j = 0; j < g.order.size(); ++j) g.position[g.order[j]] = j;
  for (size_t k = 0; k < partial.tie_positions.size(); ++k) {
    const uint32_t first = partial.tie_offsets[k], last = partial.tie_offsets[k + 1];
    uint32_t best = partial.tie_candidates[first];
    for (uint32_t i = first + 1; i < last; ++i) {
      const uint32_t w = partial.tie_candidates[i];
      if (g.order[w] < g.order[best]) best = w;
    }
    g.parallelogram[partial.tie_positions[k]][2] = static_cast<int32_t>(best);
  }
  return g;
}

}  // namespace meshseq::codec
