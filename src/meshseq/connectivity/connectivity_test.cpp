#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>

#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/connectivity/manifold_cut.h"
#include "meshseq/connectivity/tg_coder.h"
#include "meshseq/testing/testing.h"

namespace meshseq::connectivity {
namespace {

// --- helpers ----------------------------------------------------------------

// Encodes with TG, decodes, and checks the promise: the same vertex count,
// the same faces (as a multiset, orientation kept) in the input numbering,
// directly or through decoded_to_input.
void expect_round_trip(const Connectivity& c, bool keep_vertex_order, TgStats* stats = nullptr) {
  auto enc = encode_touma_gotsman(c, keep_vertex_order, stats);
  ASSERT_TRUE(enc.ok()) << enc.status().message();
  ASSERT_EQ(enc->bytes.size(), enc->symbol_bytes + enc->permutation_bytes);
  auto dec = decode(enc->bytes, c.vertex_count);
  ASSERT_TRUE(dec.ok()) << dec.status().message();
  ASSERT_EQ(dec->connectivity.vertex_count, c.vertex_count);
  std::vector<Triangle> faces = dec->connectivity.triangles;
  ASSERT_EQ(dec->traversal_order.size(), c.vertex_count);
  if (keep_vertex_order) {
    EXPECT_TRUE(enc->decoded_to_input.empty());
  } else {
    ASSERT_EQ(enc->decoded_to_input.size(), c.vertex_count);
    std::vector<uint8_t> seen(c.vertex_count, 0);
    for (uint32_t v : enc->decoded_to_input) {
      ASSERT_LT(v, c.vertex_count);
      ASSERT_FALSE(seen[v]);
      seen[v] = 1;
    }
    for (Triangle& t : faces) {
      for (uint32_t& v : t) v = enc->decoded_to_input[v];
    }
  }
  ASSERT_TRUE(same_faces(Connectivity{c.vertex_count, faces}, c));
  std::vector<uint8_t> seen(c.vertex_count, 0);
  for (uint32_t v : dec->traversal_order) {
    ASSERT_LT(v, c.vertex_count);
    ASSERT_FALSE(seen[v]) << "traversal order repeats vertex " << v;
    seen[v] = 1;
  }
}

void expect_round_trip_both(const Connectivity& c) {
  {
    SCOPED_TRACE("keep_vertex_order");
    expect_round_trip(c, true);
  }
  {
    SCOPED_TRACE("drop vertex order");
    expect_round_trip(c, false);
  }
}

// nu x nv torus (both directions wrap): a closed genus-1 manifold.
Connectivity make_torus(uint32_t nu, uint32_t nv, uint32_t offset = 0) {
  Connectivity c;
  c.vertex_count = nu * nv;
  for (uint32_t j = 0; j < nv; ++j) {
    for (uint32_t i = 0; i < nu; ++i) {
      const uint32_t a = offset + j * nu + i, b = offset + j * nu + (i + 1) % nu;
      const uint32_t d = offset + ((j + 1) % nv) * nu + i, e = offset + ((j + 1) % nv) * nu + (i + 1) % nu;
      c.triangles.push_back({a, b, e});
      c.triangles.push_back({a, e, d});
    }
  }
  return c;
}

// Connected sum of two tori through a tube: a closed genus-2 manifold.
Connectivity make_double_torus(uint32_t nu, uint32_t nv) {
  Connectivity a = make_torus(nu, nv), b = make_torus(nu, nv, nu * nv);
  // Remove the quad (faces 0 and 1) of each; its boundary loop is
  // p0 -> p1 -> p2 -> p3 (boundary half-edges run opposite to the faces).
  auto hole = [&](Connectivity& t) {
    const Triangle f0 = t.triangles[0], f1 = t.triangles[1];  // (a, b, e), (a, e, d)
    t.triangles.erase(t.triangles.begin(), t.triangles.begin() + 2);
    // The removed faces ran a -> b -> e -> d; the hole's boundary runs a -> d -> e -> b.
    return std::array<uint32_t, 4>{f0[0], f1[2], f0[2], f0[1]};
  };
  const auto p = hole(a), q = hole(b);
  Connectivity c;
  c.vertex_count = 2 * nu * nv;
  c.triangles = a.triangles;
  c.triangles.insert(c.triangles.end(), b.triangles.begin(), b.triangles.end());
  // Tube faces (p[i+1], p[i], r[i]) and (p[i+1], r[i], r[i+1]) with r = q
  // reversed, so that every tube half-edge meets its twin.
  std::array<uint32_t, 4> r{q[0], q[3], q[2], q[1]};
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    c.triangles.push_back({p[j], p[i], r[i]});
    c.triangles.push_back({p[j], r[i], r[j]});
  }
  return c;
}

// Every directed half-edge once, with its twin: closed and oriented.
bool is_closed_oriented_manifold(const Connectivity& c) {
  std::map<std::pair<uint32_t, uint32_t>, int> count;
  for (const Triangle& t : c.triangles) {
    for (int k = 0; k < 3; ++k) ++count[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [e, n] : count) {
    if (n != 1) return false;
    auto twin = count.find({e.second, e.first});
    if (twin == count.end() || twin->second != 1) return false;
  }
  return true;
}

int euler_characteristic(const Connectivity& c) {
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  std::vector<uint8_t> used(c.vertex_count, 0);
  for (const Triangle& t : c.triangles) {
    for (int k = 0; k < 3; ++k) {
      used[t[k]] = 1;
      edges[{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}] = 1;
    }
  }
  const int v = static_cast<int>(std::count(used.begin(), used.end(), 1));
  return v - static_cast<int>(edges.size()) + static_cast<int>(c.triangles.size());
}

Connectivity make_tetrahedron(uint32_t offset = 0) {
  const uint32_t o = offset;
  return {4 + o, {{o, o + 1, o + 2}, {o, o + 3, o + 1}, {o + 1, o + 3, o + 2}, {o, o + 2, o + 3}}};
}

// The private face-list loader of these tests (the OBJ reader lives in io/):
// counts `v` lines, reads `f` lines (1-based, "a/b/c" tokens, polygons fanned).
bool load_face_list(const std::string& path, Connectivity* c) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  c->vertex_count = 0;
  c->triangles.clear();
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) {
      ++c->vertex_count;
    } else if (line.rfind("f ", 0) == 0) {
      std::istringstream s(line.substr(2));
      std::vector<uint32_t> idx;
      std::string tok;
      while (s >> tok) idx.push_back(static_cast<uint32_t>(std::stoul(tok)) - 1);
      for (size_t k = 2; k < idx.size(); ++k) c->triangles.push_back({idx[0], idx[k - 1], idx[k]});
    }
  }
  return validate_connectivity(*c).ok();
}

// --- the interim coder (kept decodable) -----------------------------------

TEST(IndexDeltaCoder, RoundTripsExactlyAndRejectsTruncation) {
  Sequence s = testing::make_wave_sequence(17, 9, 1);
  auto enc = encode(s.connectivity, {Method::kIndexDelta});
  ASSERT_TRUE(enc.ok()) << enc.status().message();
  EXPECT_EQ(enc->bytes[0], static_cast<uint8_t>(Method::kIndexDelta));
  auto dec = decode(enc->bytes, s.connectivity.vertex_count);
  ASSERT_TRUE(dec.ok()) << dec.status().message();
  EXPECT_EQ(dec->connectivity, s.connectivity);
  for (size_t cut = 0; cut < enc->bytes.size(); ++cut) {
    auto bad = decode(std::span(enc->bytes).first(cut), s.connectivity.vertex_count);
    EXPECT_FALSE(bad.ok()) << "cut at " << cut;
  }
}

TEST(IndexDeltaCoder, RandomTriangleSoupsRoundTrip) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    Connectivity c;
    c.vertex_count = 1 + rng() % 50;
    int faces = static_cast<int>(rng() % 60);
    for (int f = 0; f < faces; ++f) {
      c.triangles.push_back({static_cast<uint32_t>(rng() % c.vertex_count),
                             static_cast<uint32_t>(rng() % c.vertex_count),
                             static_cast<uint32_t>(rng() % c.vertex_count)});
    }
    auto enc = encode(c, {Method::kIndexDelta});
    ASSERT_TRUE(enc.ok());
    auto dec = decode(enc->bytes, c.vertex_count);
    ASSERT_TRUE(dec.ok()) << dec.status().message();
    ASSERT_EQ(dec->connectivity, c);
  }
}

TEST(IndexDeltaCoder, OutOfRangeIndicesAreCorruptNotAccepted) {
  Connectivity c{10, {{0, 1, 9}}};
  auto enc = encode(c, {Method::kIndexDelta});
  ASSERT_TRUE(enc.ok());
  auto dec = decode(enc->bytes, 5);  // header claims fewer vertices
  ASSERT_FALSE(dec.ok());
  EXPECT_EQ(dec.status().code(), StatusCode::kCorrupt);
  EXPECT_FALSE(encode(Connectivity{2, {{0, 1, 2}}}).ok());
}

// --- Touma-Gotsman: clean manifolds ----------------------------------------

TEST(ToumaGotsman, IsTheDefaultMethod) {
  auto enc = encode(make_tetrahedron());
  ASSERT_TRUE(enc.ok()) << enc.status().message();
  EXPECT_EQ(enc->bytes[0], static_cast<uint8_t>(Method::kToumaGotsman));
}

TEST(ToumaGotsman, TetrahedronRoundTrips) {
  TgStats stats;
  expect_round_trip(make_tetrahedron(), true, &stats);
  EXPECT_EQ(stats.components, 1u);
  EXPECT_EQ(stats.adds, 1u);  // three start vertices, one add
  EXPECT_EQ(stats.splits + stats.merges + stats.dummy_vertices, 0u);
  expect_round_trip(make_tetrahedron(), false);
}

TEST(ToumaGotsman, TorusNeedsOneMergeAndDoubleTorusTwo) {
  const Connectivity torus = make_torus(7, 5);
  ASSERT_TRUE(is_closed_oriented_manifold(torus));
  ASSERT_EQ(euler_characteristic(torus), 0);
  TgStats stats;
  expect_round_trip(torus, true, &stats);
  EXPECT_EQ(stats.merges, 1u);
  EXPECT_EQ(stats.dummy_vertices, 0u);
  expect_round_trip(torus, false);

  const Connectivity dt = make_double_torus(6, 5);
  ASSERT_TRUE(is_closed_oriented_manifold(dt));
  ASSERT_EQ(euler_characteristic(dt), -2);
  expect_round_trip(dt, true, &stats);
  EXPECT_EQ(stats.merges, 2u);
  expect_round_trip(dt, false);
}

TEST(ToumaGotsman, GridWithBoundaryUsesOneDummyVertex) {
  Sequence s = testing::make_wave_sequence(12, 9, 1);
  TgStats stats;
  expect_round_trip(s.connectivity, true, &stats);
  EXPECT_EQ(stats.dummy_vertices, 1u);
  EXPECT_EQ(stats.copied_vertices, 0u);
  expect_round_trip(s.connectivity, false);
}

TEST(ToumaGotsman, SeveralComponentsAndIsolatedVertices) {
  Connectivity c = make_torus(5, 4);
  const Connectivity t = make_tetrahedron(c.vertex_count + 3);  // 3 isolated vertices before it
  c.vertex_count = t.vertex_count + 2;                          // and 2 after
  c.triangles.insert(c.triangles.end(), t.triangles.begin(), t.triangles.end());
  Sequence grid = testing::make_wave_sequence(4, 4, 1);
  for (Triangle tri : grid.connectivity.triangles) {
    for (uint32_t& v : tri) v += c.vertex_count;
    c.triangles.push_back(tri);
  }
  c.vertex_count += 16;
  TgStats stats;
  expect_round_trip(c, true, &stats);
  EXPECT_EQ(stats.components, 3u);
  EXPECT_EQ(stats.isolated_vertices, 5u);
  expect_round_trip(c, false);
}

TEST(ToumaGotsman, EmptyAndFacelessInputs) {
  expect_round_trip_both(Connectivity{0, {}});
  expect_round_trip_both(Connectivity{7, {}});
}

TEST(ToumaGotsman, HighValencesAndLongBoundariesUseTheEscapes) {
  // A bipyramid: two apexes of valence 40 around a ring of valence-4 vertices.
  Connectivity c;
  const uint32_t n = 40;
  c.vertex_count = n + 2;
  for (uint32_t i = 0; i < n; ++i) {
    c.triangles.push_back({n, i, (i + 1) % n});
    c.triangles.push_back({n + 1, (i + 1) % n, i});
  }
  ASSERT_TRUE(is_closed_oriented_manifold(c));
  expect_round_trip_both(c);
  // Without its lower half: a cone whose boundary loop has 40 edges.
  c.triangles.erase(
      std::remove_if(c.triangles.begin(), c.triangles.end(), [&](const Triangle& t) { return t[0] == n + 1; }),
      c.triangles.end());
  TgStats stats;
  expect_round_trip(c, true, &stats);
  EXPECT_EQ(stats.dummy_vertices, 1u);
  EXPECT_EQ(stats.isolated_vertices, 1u);
}

TEST(ToumaGotsman, ValenceTwoPillowAndMultiEdges) {
  // Two faces on the same three vertices, opposite orientations: a closed
  // manifold whose vertices all have valence 2.
  expect_round_trip_both(Connectivity{3, {{0, 1, 2}, {0, 2, 1}}});
  // A 2 x 3 torus has two distinct edges between some vertex pairs.
  expect_round_trip_both(make_torus(2, 3));
  expect_round_trip_both(make_torus(3, 2));
}

TEST(ToumaGotsman, TraversalOrderIsTheOrderOfTheReorderedOutput) {
  Sequence s = testing::make_wave_sequence(9, 7, 1);
  auto dropped = encode_touma_gotsman(s.connectivity, false);
  auto kept = encode_touma_gotsman(s.connectivity, true);
  ASSERT_TRUE(dropped.ok() && kept.ok());
  auto dec_dropped = decode(dropped->bytes, s.connectivity.vertex_count);
  auto dec_kept = decode(kept->bytes, s.connectivity.vertex_count);
  ASSERT_TRUE(dec_dropped.ok() && dec_kept.ok());
  // Same traversal either way: the kept order's traversal_order is the
  // renumbering the dropped order reports, and the dropped output is in
  // traversal order.
  EXPECT_EQ(dec_kept->traversal_order, dropped->decoded_to_input);
  for (uint32_t k = 0; k < dec_dropped->traversal_order.size(); ++k) {
    ASSERT_EQ(dec_dropped->traversal_order[k], k);
  }
  // And dropping the permutation saves exactly its bytes.
  EXPECT_EQ(dropped->permutation_bytes, 0u);
  EXPECT_EQ(kept->symbol_bytes, dropped->symbol_bytes);
  EXPECT_GT(kept->permutation_bytes, 0u);
}

TEST(ToumaGotsman, EncodingIsDeterministic) {
  const Connectivity c = make_double_torus(5, 4);
  auto a = encode(c), b = encode(c);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->bytes, b->bytes);
}

// --- Touma-Gotsman: input that is not a clean manifold ---------------------

TEST(ToumaGotsman, NonManifoldEdgeIsCutAndGluedBack) {
  // Three faces on the edge 0-1 (a fin), plus a fourth on the far side.
  Connectivity c{6, {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {1, 5, 2}}};
  TgStats stats;
  expect_round_trip(c, true, &stats);
  EXPECT_EQ(stats.cut_half_edges, 3u);
  EXPECT_GT(stats.copied_vertices, 0u);
  expect_round_trip(c, false);
}

TEST(ToumaGotsman, NonManifoldVertexIsSplitAndGluedBack) {
  // Two tetrahedra sharing vertex 0 only.
  Connectivity c = make_tetrahedron();
  Connectivity t = make_tetrahedron(3);  // vertices 3..6; 3 becomes 0 below
  for (Triangle tri : t.triangles) {
    for (uint32_t& v : tri) v = v == 3 ? 0 : v;
    c.triangles.push_back(tri);
  }
  c.vertex_count = 7;
  TgStats stats;
  expect_round_trip(c, true, &stats);
  EXPECT_EQ(stats.copied_vertices, 1u);
  EXPECT_EQ(stats.components, 2u);
  expect_round_trip(c, false);
  // Two fans of a grid's corner touching at one vertex (a bow tie).
  expect_round_trip_both(Connectivity{5, {{0, 1, 2}, {0, 3, 4}}});
}

TEST(ToumaGotsman, InconsistentOrientationAndMoebiusStrip) {
  Sequence s = testing::make_wave_sequence(6, 5, 1);
  Connectivity c = s.connectivity;
  std::swap(c.triangles[7][1], c.triangles[7][2]);
  std::swap(c.triangles[12][0], c.triangles[12][1]);
  expect_round_trip_both(c);
  // A Moebius strip: a 6 x 2 strip glued with a half twist.
  Connectivity m;
  const uint32_t n = 6;
  m.vertex_count = 2 * n;
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t a = i, b = n + i, c2 = (i + 1) % n, d = n + (i + 1) % n;
    if (i + 1 == n) std::swap(c2, d);  // the twist
    m.triangles.push_back({a, c2, d});
    m.triangles.push_back({a, d, b});
  }
  expect_round_trip_both(m);
}

TEST(ToumaGotsman, DuplicateAndDegenerateFacesComeBackAsInput) {
  Sequence s = testing::make_wave_sequence(5, 4, 1);
  Connectivity c = s.connectivity;
  c.triangles.push_back(c.triangles[3]);                                             // duplicate
  c.triangles.push_back({c.triangles[3][1], c.triangles[3][2], c.triangles[3][0]});  // rotated
  c.triangles.push_back({c.triangles[5][0], c.triangles[5][2], c.triangles[5][1]});  // flipped twin
  c.triangles.push_back({2, 2, 7});                                                  // degenerate
  c.triangles.push_back({4, 4, 4});
  c.triangles.push_back({2, 2, 7});
  TgStats stats;
  expect_round_trip(c, true, &stats);
  EXPECT_EQ(stats.extra_faces, 5u);  // the flipped twin stays in the manifold (cut)
  expect_round_trip(c, false);
}

// Random small meshes: pieces of tori and grids with holes, flips,
// duplicates, degenerate faces, shuffled numbering and face order; and pure
// triangle soups.
Connectivity random_mesh(std::mt19937& rng) {
  auto pick = [&](uint32_t n) { return static_cast<uint32_t>(rng() % n); };
  Connectivity c;
  if (pick(4) == 0) {
    c.vertex_count = 1 + pick(12);
    const uint32_t faces = pick(20);
    for (uint32_t f = 0; f < faces; ++f) {
      c.triangles.push_back({pick(c.vertex_count), pick(c.vertex_count), pick(c.vertex_count)});
    }
    return c;
  }
  const int pieces = 1 + static_cast<int>(pick(3));
  for (int p = 0; p < pieces; ++p) {
    Connectivity piece = pick(2) ? make_torus(2 + pick(5), 2 + pick(5))
                                 : testing::make_wave_sequence(2 + pick(5), 2 + pick(5), 1).connectivity;
    for (Triangle t : piece.triangles) {
      if (pick(8) == 0) continue;  // holes
      for (uint32_t& v : t) v += c.vertex_count;
      if (pick(20) == 0) std::swap(t[0], t[1]);  // flips
      c.triangles.push_back(t);
      if (pick(30) == 0) c.triangles.push_back(t);  // duplicates
    }
    c.vertex_count += piece.vertex_count;
  }
  const uint32_t extra = pick(4);  // isolated vertices
  c.vertex_count += extra;
  if (pick(3) == 0 && c.vertex_count > 2) {
    // Glue: identify two random vertices (makes non-manifold vertices/edges).
    const uint32_t a = pick(c.vertex_count), b = pick(c.vertex_count);
    for (Triangle& t : c.triangles) {
      for (uint32_t& v : t) v = v == b ? a : v;
    }
  }
  if (pick(10) == 0 && c.vertex_count > 0) c.triangles.push_back({0, 0, pick(c.vertex_count)});
  std::vector<uint32_t> relabel(c.vertex_count);
  std::iota(relabel.begin(), relabel.end(), 0u);
  std::shuffle(relabel.begin(), relabel.end(), rng);
  for (Triangle& t : c.triangles) {
    for (uint32_t& v : t) v = relabel[v];
    std::rotate(t.begin(), t.begin() + pick(3), t.end());
  }
  std::shuffle(c.triangles.begin(), c.triangles.end(), rng);
  return c;
}

TEST(ToumaGotsman, ThousandsOfRandomSmallMeshesRoundTrip) {
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 3000; ++trial) {
    const Connectivity c = random_mesh(rng);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << ": " << c.vertex_count << " vertices, "
                                      << c.triangles.size() << " faces");
    expect_round_trip(c, trial % 2 == 0);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

}  // namespace
}  // namespace meshseq::connectivity

namespace meshseq::connectivity {
namespace {

// --- Touma-Gotsman: the real meshes ----------------------------------------

struct RealMesh {
  const char* name;
  double max_symbol_bits;       // per vertex; the target is 2.5
  double max_permutation_bits;  // per vertex
};

void PrintTo(const RealMesh& mesh, std::ostream* os) { *os << mesh.name; }

class RealMeshes : public ::testing::TestWithParam<RealMesh> {};

// Bounds a little above what the coder reaches today (docs/CONNECTIVITY.md),
// so that a change that costs bits shows up here.
INSTANTIATE_TEST_SUITE_P(Data, RealMeshes,
                         ::testing::Values(RealMesh{"chicken", 2.40, 5.1}, RealMesh{"cow", 1.75, 3.4},
                                           RealMesh{"horse-gallop", 1.85, 4.8}, RealMesh{"samba", 2.05, 7.2}),
                         [](const ::testing::TestParamInfo<RealMesh>& param) {
                           std::string n = param.param.name;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST_P(RealMeshes, RoundTripWithinTheRateBounds) {
  const RealMesh& mesh = GetParam();
  MESHSEQ_REQUIRE_DATA(path, std::string(mesh.name) + "/" + mesh.name + ".obj");
  Connectivity c;
  ASSERT_TRUE(load_face_list(path, &c)) << path;
  expect_round_trip(c, true);
  expect_round_trip(c, false);
  auto enc = encode(c);
  ASSERT_TRUE(enc.ok());
  EXPECT_EQ(enc->bytes[0], static_cast<uint8_t>(Method::kToumaGotsman));
  EXPECT_LE(8.0 * enc->symbol_bytes / c.vertex_count, mesh.max_symbol_bits);
  EXPECT_LE(8.0 * enc->permutation_bytes / c.vertex_count, mesh.max_permutation_bits);
}

// --- Touma-Gotsman: corrupt and hostile streams ----------------------------

// A small mesh that exercises every part of the stream: boundaries (dummy
// vertices), a non-manifold edge (copies), duplicate and degenerate faces
// (extra faces), an isolated vertex, and the permutation.
Connectivity small_everything_mesh() {
  Connectivity c = testing::make_wave_sequence(5, 4, 1).connectivity;
  c.triangles.push_back({0, 1, 20});      // a fin on the edge 0-1
  c.triangles.push_back(c.triangles[2]);  // a duplicate
  c.triangles.push_back({3, 3, 9});       // degenerate
  c.vertex_count = 22;                    // 21 is isolated
  std::mt19937 rng(5);
  std::vector<uint32_t> relabel(c.vertex_count);
  std::iota(relabel.begin(), relabel.end(), 0u);
  std::shuffle(relabel.begin(), relabel.end(), rng);
  for (Triangle& t : c.triangles) {
    for (uint32_t& v : t) v = relabel[v];
  }
  return c;
}

// What decode may return for bytes it did not make: an error, or a valid
// connectivity of the stated vertex count.
void expect_error_or_valid(std::span<const uint8_t> bytes, uint32_t vertex_count) {
  auto dec = decode(bytes, vertex_count);
  if (!dec.ok()) {
    EXPECT_FALSE(dec.status().message().empty());
    return;
  }
  ASSERT_EQ(dec->connectivity.vertex_count, vertex_count);
  ASSERT_TRUE(validate_connectivity(dec->connectivity).ok());
  ASSERT_EQ(dec->traversal_order.size(), vertex_count);
  std::vector<uint8_t> seen(vertex_count, 0);
  for (uint32_t v : dec->traversal_order) {
    ASSERT_LT(v, vertex_count);
    ASSERT_FALSE(seen[v]);
    seen[v] = 1;
  }
}

TEST(ToumaGotsmanCorrupt, EveryTruncationIsAnErrorAndAnExtraByteToo) {
  const Connectivity c = small_everything_mesh();
  for (bool keep : {true, false}) {
    auto enc = encode(c, {Method::kToumaGotsman, keep});
    ASSERT_TRUE(enc.ok());
    for (size_t cut = 0; cut < enc->bytes.size(); ++cut) {
      auto bad = decode(std::span(enc->bytes).first(cut), c.vertex_count);
      ASSERT_FALSE(bad.ok()) << "cut at " << cut << " of " << enc->bytes.size();
      EXPECT_TRUE(bad.status().code() == StatusCode::kTruncated || bad.status().code() == StatusCode::kCorrupt)
          << bad.status().message();
    }
    std::vector<uint8_t> longer = enc->bytes;
    longer.push_back(0);
    EXPECT_FALSE(decode(longer, c.vertex_count).ok());
  }
}

TEST(ToumaGotsmanCorrupt, EveryFlippedByteGivesAnErrorOrAValidMesh) {
  const Connectivity c = small_everything_mesh();
  auto enc = encode(c);
  ASSERT_TRUE(enc.ok());
  int errors = 0;
  for (size_t i = 1; i < enc->bytes.size(); ++i) {
    for (uint8_t flip : {0x01, 0x10, 0x80, 0xFF}) {
      std::vector<uint8_t> bad = enc->bytes;
      bad[i] ^= flip;
      SCOPED_TRACE(::testing::Message() << "byte " << i << " ^ " << int(flip));
      expect_error_or_valid(bad, c.vertex_count);
      if (::testing::Test::HasFatalFailure()) return;
      errors += !decode(bad, c.vertex_count).ok();
    }
  }
  // Almost every corruption is caught (the range coder consumes exactly).
  EXPECT_GT(errors, static_cast<int>(3 * (enc->bytes.size() - 1)));
}

TEST(ToumaGotsmanCorrupt, RandomBytesNeverCrash) {
  std::mt19937 rng(77);
  const Connectivity c = small_everything_mesh();
  auto enc = encode(c);
  ASSERT_TRUE(enc.ok());
  for (int trial = 0; trial < 3000; ++trial) {
    // Keep a valid header half of the time, so the traversal gets garbage.
    std::vector<uint8_t> bytes = enc->bytes;
    const size_t from = trial % 2 ? 1 + rng() % 6 : 1;
    for (size_t i = from; i < bytes.size(); ++i) bytes[i] = static_cast<uint8_t>(rng());
    expect_error_or_valid(bytes, c.vertex_count);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

TEST(ToumaGotsmanCorrupt, HeaderCountsAreCheckedBeforeAnythingIsSized) {
  auto header = [](uint64_t flags, uint64_t vertices, uint64_t faces, uint64_t extra, uint64_t symbol_bytes,
                   size_t payload) {
    std::vector<uint8_t> b{static_cast<uint8_t>(Method::kToumaGotsman)};
    for (uint64_t v : {flags, vertices, faces, extra, symbol_bytes}) {
      while (v >= 0x80) {
        b.push_back(static_cast<uint8_t>(v | 0x80));
        v >>= 7;
      }
      b.push_back(static_cast<uint8_t>(v));
    }
    b.resize(b.size() + payload, 0);
    return b;
  };
  auto code = [](const std::vector<uint8_t>& b, uint32_t v, DecodeLimits limits = {}) {
    auto d = decode(b, v, limits);
    return d.ok() ? StatusCode::kOk : d.status().code();
  };
  // Far more faces than the limit, or than 5 bytes can carry.
  EXPECT_EQ(code(header(0, 3, uint64_t{1} << 40, 0, 5, 5), 3), StatusCode::kLimitExceeded);
  EXPECT_EQ(code(header(0, 3, 1u << 24, 0, 5, 5), 3), StatusCode::kCorrupt);
  EXPECT_EQ(code(header(0, 3, 4, 1u << 30, 5, 5), 3), StatusCode::kLimitExceeded);
  // Counts that no closed manifold has.
  EXPECT_EQ(code(header(0, 3, 3, 0, 5, 5), 3), StatusCode::kCorrupt);
  EXPECT_EQ(code(header(0, 100, 4, 0, 5, 5), 3), StatusCode::kCorrupt);
  // A symbol stream longer than the chunk, unknown flags, trailing bytes.
  EXPECT_EQ(code(header(0, 4, 4, 0, 50, 5), 4), StatusCode::kTruncated);
  EXPECT_EQ(code(header(64, 4, 4, 0, 5, 5), 4), StatusCode::kUnsupported);
  EXPECT_EQ(code(header(0, 4, 4, 0, 5, 6), 4), StatusCode::kCorrupt);
  // The caller's limits apply to what a valid stream decodes to.
  const Connectivity torus = make_torus(6, 6);
  auto enc = encode(torus);
  ASSERT_TRUE(enc.ok());
  DecodeLimits tight;
  tight.max_triangles = 40;
  EXPECT_EQ(code(enc->bytes, torus.vertex_count, tight), StatusCode::kLimitExceeded);
  tight = {};
  tight.max_vertices = 10;
  EXPECT_EQ(code(enc->bytes, torus.vertex_count, tight), StatusCode::kLimitExceeded);
  // A vertex count below what the stream holds.
  EXPECT_EQ(code(enc->bytes, torus.vertex_count - 1), StatusCode::kCorrupt);
}

}  // namespace
}  // namespace meshseq::connectivity

namespace meshseq::connectivity {
namespace {

// --- Touma-Gotsman: golden bytes of bitstream version 1 --------------------
// Kept forever: old files must stay readable. If an encoder change alters
// these bytes on purpose, add new vectors, keep these decoding.

Connectivity golden_grid() {
  Connectivity g = testing::make_wave_sequence(4, 3, 1).connectivity;
  g.triangles.push_back({0, 1, 11});  // a fin on the edge 0-1: vertex copies
  g.triangles.push_back({2, 2, 5});   // degenerate
  g.vertex_count = 13;                // 12 is isolated
  return g;
}

TEST(ToumaGotsmanGolden, Version1StreamsDecodeAndReencodeIdentically) {
  const std::vector<uint8_t> tetra_bytes{0x01, 0x04, 0x04, 0x04, 0x00, 0x07, 0x00, 0xfa, 0x9a, 0x8a,
                                         0x72, 0x46, 0x9d, 0x00, 0x42, 0x27, 0x0f, 0xff, 0x00};
  const std::vector<uint8_t> grid_bytes{0x01, 0x07, 0x11, 0x1a, 0x01, 0x11, 0x00, 0x9c, 0x65, 0xc2, 0xa4,
                                        0x7e, 0x4e, 0x48, 0xef, 0x45, 0xd3, 0x8c, 0x5a, 0x5f, 0x02, 0xdd,
                                        0xac, 0x00, 0x91, 0x63, 0x2d, 0xa8, 0x62, 0x31, 0xc0, 0x34, 0x90};
  const std::pair<Connectivity, std::vector<uint8_t>> cases[] = {{make_tetrahedron(), tetra_bytes},
                                                                 {golden_grid(), grid_bytes}};
  for (const auto& [mesh, bytes] : cases) {
    auto dec = decode(bytes, mesh.vertex_count);
    ASSERT_TRUE(dec.ok()) << dec.status().message();
    EXPECT_TRUE(same_faces(dec->connectivity, mesh));
    auto enc = encode(mesh);
    ASSERT_TRUE(enc.ok());
    EXPECT_EQ(enc->bytes, bytes);
  }
}

}  // namespace
}  // namespace meshseq::connectivity
