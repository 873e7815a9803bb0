#include "meshseq/connectivity/manifold_cut.h"

#include <algorithm>

namespace meshseq::connectivity {
namespace {

// Items grouped by a key below `keys` (a counting sort, stable): rows
// start[k] .. start[k + 1] of `items`.
struct Buckets {
  std::vector<uint32_t> start;
  std::vector<uint32_t> items;

  template <typename KeyOf>
  Buckets(size_t keys, uint32_t count, KeyOf key_of) : start(keys + 1, 0), items(count) {
    for (uint32_t i = 0; i < count; ++i) ++start[key_of(i) + 1];
    for (size_t k = 1; k <= keys; ++k) start[k] += start[k - 1];
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t i = 0; i < count; ++i) items[fill[key_of(i)]++] = i;
  }
};

// Step 1: the faces the manifold keeps (input indices, in order); the rest
// go to `extra`. Duplicates are found among the faces sharing their smallest
// vertex, so the work is linear but for vertices in very many faces.
std::vector<uint32_t> keep_proper_faces(const Connectivity& c, std::vector<uint32_t>* extra) {
  const uint32_t n = static_cast<uint32_t>(c.triangles.size());
  std::vector<uint8_t> is_extra(n, 0);
  // Rotation keeps the orientation: key each face by its smallest vertex
  // and the two that follow it.
  auto smallest = [&](uint32_t f) {
    const Triangle& t = c.triangles[f];
    return t[0] < t[1] ? (t[0] < t[2] ? 0 : 2) : (t[1] < t[2] ? 1 : 2);
  };
  for (uint32_t f = 0; f < n; ++f) {
    const Triangle& t = c.triangles[f];
    is_extra[f] = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
  }
  const Buckets by_smallest(c.vertex_count, n, [&](uint32_t f) { return c.triangles[f][smallest(f)]; });
  std::vector<std::pair<uint64_t, uint32_t>> group;  // (the two other vertices, face)
  for (uint32_t v = 0; v < c.vertex_count; ++v) {
    group.clear();
    for (uint32_t i = by_smallest.start[v]; i < by_smallest.start[v + 1]; ++i) {
      const uint32_t f = by_smallest.items[i];
      if (is_extra[f]) continue;
      const int k = smallest(f);
      const Triangle& t = c.triangles[f];
      group.emplace_back(uint64_t{t[(k + 1) % 3]} << 32 | t[(k + 2) % 3], f);
    }
    if (group.size() < 2) continue;
    // Equal faces end up side by side, the first in input order first.
    std::sort(group.begin(), group.end());
    for (size_t i = 1; i < group.size(); ++i) {
      if (group[i].first == group[i - 1].first) is_extra[group[i].second] = 1;
    }
  }
  std::vector<uint32_t> kept;
  kept.reserve(n);
  for (uint32_t f = 0; f < n; ++f) (is_extra[f] ? *extra : kept).push_back(f);
  return kept;
}

// The next boundary half-edge of a loop: from the boundary half-edge opposite
// `c` (a -> b), swing around b to b's outgoing boundary half-edge.
CornerIndex next_boundary(const CornerTable& t, CornerIndex c) {
  CornerIndex k = c;
  while (t.opposite(next(k)).valid()) k = t.opposite(next(k));
  return next(k);
}

}  // namespace

StatusOr<ClosedManifold> cut_into_closed_manifold(const Connectivity& c) {
  // Dummy faces never outnumber the corners of real faces, so 4 x 3 x F
  // corners must fit 32 bits (minus the invalid value).
  if (c.triangles.size() > (1u << 28)) {
    return LimitExceeded("connectivity: {} triangles exceed the coder's limit of {}", c.triangles.size(), 1u << 28);
  }
  ClosedManifold m;
  const std::vector<uint32_t> kept = keep_proper_faces(c, &m.extra_faces);
  const size_t faces = kept.size();
  const size_t corners = 3 * faces;
  m.real_face_count = faces;

  // Corners of the kept faces, still with input vertex numbers, and the
  // half-edge opposite each: its smaller and larger vertex, and whether it
  // runs from the smaller (the vertex after the corner) to the larger.
  std::vector<uint32_t> corner_input(corners), lo(corners), hi(corners);
  std::vector<uint8_t> runs_up(corners);
  for (size_t f = 0; f < faces; ++f) {
    const Triangle& t = c.triangles[kept[f]];
    for (int j = 0; j < 3; ++j) {
      const size_t k = 3 * f + j;
      const uint32_t from = t[(j + 1) % 3], to = t[(j + 2) % 3];
      corner_input[k] = t[j];
      lo[k] = std::min(from, to);
      hi[k] = std::max(from, to);
      runs_up[k] = from < to;
    }
  }
  auto input_vertex_at = [&](uint32_t corner) { return corner_input[corner]; };

  // Step 2: glue half-edge pairs. Each corner names the half-edge opposite it
  // (from the vertex after it to the vertex before it). Grouped by their
  // smaller vertex, then by the larger one through per-vertex scratch
  // counters, all uses of an edge meet in linear time.
  const Buckets by_low(c.vertex_count, static_cast<uint32_t>(corners), [&](uint32_t k) { return lo[k]; });
  constexpr uint32_t kNone = 0xFFFFFFFFu;
  // Per larger vertex: the low vertex whose row set it, the edge's uses, and
  // one corner running low -> high (up) and one high -> low (down).
  std::vector<uint32_t> stamp(c.vertex_count, kNone), uses(c.vertex_count), up(c.vertex_count), down(c.vertex_count);

  m.table.reserve_faces(faces + corners);
  for (size_t f = 0; f < faces; ++f) {
    m.table.add_face(VertexIndex(), VertexIndex(), VertexIndex());
  }
  for (uint32_t v = 0; v < c.vertex_count; ++v) {
    const uint32_t first = by_low.start[v], last = by_low.start[v + 1];
    for (uint32_t i = first; i < last; ++i) {
      const uint32_t k = by_low.items[i], h = hi[k];
      if (stamp[h] != v) {
        stamp[h] = v;
        uses[h] = 0;
        up[h] = down[h] = kNone;
      }
      ++uses[h];
      (runs_up[k] ? up[h] : down[h]) = k;
    }
    for (uint32_t i = first; i < last; ++i) {
      const uint32_t k = by_low.items[i], h = hi[k];
      if (k != (up[h] != kNone ? up[h] : down[h])) continue;  // once per edge
      if (uses[h] == 2 && up[h] != kNone && down[h] != kNone) {
        m.table.link(CornerIndex(up[h]), CornerIndex(down[h]));
      } else if (uses[h] >= 2) {
        m.cut_half_edges += uses[h];
      }
    }
  }

  // Step 3: one manifold vertex per fan, numbered by its first corner. The
  // corners of a fan are reached by swinging across glued half-edges.
  std::vector<uint32_t> fan_vertex(corners, kDummyVertex);
  std::vector<uint8_t> input_seen(c.vertex_count, 0);
  uint32_t vertex_count = 0;
  auto swing_in = [&](CornerIndex k) {  // across the half-edge into k's vertex
    const CornerIndex o = m.table.opposite(next(k));
    return o.valid() ? next(o) : o;
  };
  auto swing_out = [&](CornerIndex k) {  // across the half-edge out of it
    const CornerIndex o = m.table.opposite(prev(k));
    return o.valid() ? prev(o) : o;
  };
  for (uint32_t k = 0; k < corners; ++k) {
    if (fan_vertex[k] != kDummyVertex) continue;
    const uint32_t id = vertex_count++;
    const uint32_t iv = input_vertex_at(k);
    m.input_vertex.push_back(iv);
    if (input_seen[iv]) ++m.copied_vertices;
    input_seen[iv] = 1;
    fan_vertex[k] = id;
    CornerIndex e = swing_in(CornerIndex(k));
    for (; e.valid() && e.value() != k; e = swing_in(e)) fan_vertex[e.value()] = id;
    if (!e.valid()) {  // an open fan: the other way round too
      for (e = swing_out(CornerIndex(k)); e.valid(); e = swing_out(e)) fan_vertex[e.value()] = id;
    }
  }
  for (uint32_t k = 0; k < corners; ++k) m.table.set_vertex(CornerIndex(k), VertexIndex(fan_vertex[k]));

  // Step 4: close each boundary loop with a dummy vertex. For the boundary
  // half-edge a -> b of loop i the dummy face is (b, a, D): its half-edge
  // b -> a glues to the boundary, its spokes to the neighbouring dummy faces.
  std::vector<uint8_t> looped(corners, 0);
  std::vector<CornerIndex> loop;
  for (uint32_t k = 0; k < corners; ++k) {
    if (m.table.opposite(CornerIndex(k)).valid() || looped[k]) continue;
    loop.clear();
    CornerIndex e(k);
    do {
      if (looped[e.value()] || loop.size() > corners) {
        return Internal("connectivity: boundary loop through corner {} does not close", k);
      }
      looped[e.value()] = 1;
      loop.push_back(e);
      e = next_boundary(m.table, e);
    } while (e != CornerIndex(k));
    const VertexIndex dummy(vertex_count++);
    m.input_vertex.push_back(kDummyVertex);
    ++m.dummy_vertices;
    m.boundary_half_edges += loop.size();
    const size_t first_face = m.table.face_count();
    for (CornerIndex h : loop) {
      const VertexIndex a = m.table.vertex(next(h)), b = m.table.vertex(prev(h));
      const FaceIndex f = m.table.add_face(b, a, dummy);
      m.table.link(CornerIndex(3 * f.value() + 2), h);
    }
    for (size_t i = 0; i < loop.size(); ++i) {
      const uint32_t f = static_cast<uint32_t>(first_face + i);
      const uint32_t g = static_cast<uint32_t>(first_face + (i + 1) % loop.size());
      // Face f's spoke D -> b (opposite its corner 1) meets face g's a -> D
      // (opposite its corner 0), g's a being f's b.
      m.table.link(CornerIndex(3 * f + 1), CornerIndex(3 * g));
    }
  }
  m.table.set_vertex_count(vertex_count);

  m.valence.resize(vertex_count, 0);
  for (uint32_t k = 0; k < m.table.corner_count(); ++k) ++m.valence[m.table.vertex(CornerIndex(k))];
  return m;
}

}  // namespace meshseq::connectivity
