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

namespace {

void add_neighbourhoods(const Connectivity& c, const std::vector<uint32_t>& off, const std::vector<uint32_t>& adj,
                        CodingGraph& g);

}  // namespace

CodingGraph make_graph_in_order(const Connectivity& c, std::span<const uint32_t> order) {
  std::vector<uint32_t> off, adj;
  adjacency(c, &off, &adj);
  CodingGraph g;
  g.order.assign(order.begin(), order.end());
  g.position.assign(c.vertex_count, 0);
  for (uint32_t j = 0; j < g.order.size(); ++j) g.position[g.order[j]] = j;
  add_neighbourhoods(c, off, adj, g);
  return g;
}

CodingGraph make_breadth_first_graph(const Connectivity& c) {
  const uint32_t n = c.vertex_count;
  std::vector<uint32_t> off, adj;
  adjacency(c, &off, &adj);
  CodingGraph g;
  g.order.reserve(n);
  g.position.assign(n, UINT32_MAX);
  std::vector<uint32_t> queue;
  queue.reserve(n);
  for (uint32_t s = 0; s < n; ++s) {
    if (g.position[s] != UINT32_MAX) continue;
    g.position[s] = static_cast<uint32_t>(g.order.size());
    g.order.push_back(s);
    queue.assign(1, s);
    for (size_t head = 0; head < queue.size(); ++head) {
      const uint32_t v = queue[head];
      for (uint32_t k = off[v]; k < off[v + 1]; ++k) {
        const uint32_t w = adj[k];
        if (g.position[w] != UINT32_MAX) continue;
        g.position[w] = static_cast<uint32_t>(g.order.size());
        g.order.push_back(w);
        queue.push_back(w);
      }
    }
  }
  add_neighbourhoods(c, off, adj, g);
  return g;
}

namespace {

void add_neighbourhoods(const Connectivity& c, const std::vector<uint32_t>& off, const std::vector<uint32_t>& adj,
                        CodingGraph& g) {
  const uint32_t n = c.vertex_count;
  // Causal neighbours, as positions.
  g.offsets.assign(size_t{n} + 1, 0);
  for (uint32_t j = 0; j < n; ++j) {
    const uint32_t v = g.order[j];
    uint32_t count = 0;
    for (uint32_t k = off[v]; k < off[v + 1]; ++k) count += g.position[adj[k]] < j;
    g.offsets[j + 1] = g.offsets[j] + count;
  }
  g.neighbours.resize(g.offsets[n]);
  for (uint32_t j = 0; j < n; ++j) {
    const uint32_t v = g.order[j];
    uint32_t* out = g.neighbours.data() + g.offsets[j];
    for (uint32_t k = off[v]; k < off[v + 1]; ++k) {
      if (g.position[adj[k]] < j) *out++ = g.position[adj[k]];
    }
    std::sort(g.neighbours.data() + g.offsets[j], out);
  }
  // Parallelograms: for each triangle (v, a, b) with a and b coded before v,
  // the vertex w across edge (a, b) in another triangle, coded before v: the
  // first triangle in triangle order that has one, and of its edge's other
  // triangles the lowest such w (deterministic). The triangles of each
  // vertex in CSR form find an edge's triangles without sorting.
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
  for (const Triangle& t : c.triangles) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = t[k], a = t[(k + 1) % 3], b = t[(k + 2) % 3];
      const uint32_t jv = g.position[v], ja = g.position[a], jb = g.position[b];
      if (g.parallelogram[jv][0] >= 0 || ja >= jv || jb >= jv || a == b) continue;
      uint32_t best = UINT32_MAX;
      for (uint32_t i = face_offsets[a]; i < face_offsets[a + 1]; ++i) {
        const Triangle& u = c.triangles[faces[i]];
        // Each occurrence of edge (a, b) in u gives the vertex opposite it.
        for (int e = 0; e < 3; ++e) {
          const uint32_t p = u[e], q = u[(e + 1) % 3];
          if (!((p == a && q == b) || (p == b && q == a))) continue;
          const uint32_t w = u[(e + 2) % 3];
          if (w != v && w != a && w != b && g.position[w] < jv) best = std::min(best, w);
        }
      }
      if (best != UINT32_MAX) {
        g.parallelogram[jv] = {static_cast<int32_t>(ja), static_cast<int32_t>(jb),
                               static_cast<int32_t>(g.position[best])};
      }
    }
  }
}

}  // namespace

CodingGraph coding_graph_for(const FileHeader& header, const Connectivity& connectivity,
                             std::span<const uint32_t> traversal) {
  const bool in_traversal = header.traversal_order && traversal.size() == header.vertex_count;
  if (header.profile == Profile::kPaper) {
    CodingGraph g = make_index_graph(header.vertex_count);
    if (in_traversal) {
      g.order.assign(traversal.begin(), traversal.end());
      for (uint32_t j = 0; j < g.order.size(); ++j) g.position[g.order[j]] = j;
    }
    return g;
  }
  return in_traversal ? make_graph_in_order(connectivity, traversal) : make_breadth_first_graph(connectivity);
}

}  // namespace meshseq::codec
