#include "tg_static.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <unordered_map>

#include "meshseq/entropy/integer_coder.h"
#include "meshseq/entropy/range_coder.h"

namespace meshseq::rd {
namespace {

constexpr std::string_view kMagic = "RDTG";

// How a vertex is predicted from the vertices decoded before it.
enum Kind : uint8_t { kFirst, kPrevious, kNeighbour, kEdge, kParallelogram, kKinds };

struct Predictor {
  Kind kind = kFirst;
  uint32_t a = 0, b = 0, c = 0;  // parallelogram a + b - c; edge (a + b) / 2; neighbour a
};

// The prediction of every vertex, in coding order: depends only on the
// connectivity and the order, so the decoder derives the same table.
std::vector<Predictor> make_predictors(const Connectivity& conn, const std::vector<uint32_t>& order) {
  const uint32_t n = conn.vertex_count;
  std::vector<uint32_t> rank(n, 0);
  for (uint32_t i = 0; i < order.size(); ++i) rank[order[i]] = i;
  // Vertex -> incident triangles, edge -> opposite vertices.
  std::vector<uint32_t> start(n + 1, 0);
  for (const Triangle& t : conn.triangles) {
    for (uint32_t v : t) ++start[v + 1];
  }
  for (uint32_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> fill(start.begin(), start.end() - 1), incident(start[n]);
  std::unordered_multimap<uint64_t, uint32_t> opposite;
  opposite.reserve(conn.triangles.size() * 3);
  auto key = [](uint32_t x, uint32_t y) { return x < y ? (uint64_t{x} << 32 | y) : (uint64_t{y} << 32 | x); };
  for (uint32_t f = 0; f < conn.triangles.size(); ++f) {
    const Triangle& t = conn.triangles[f];
    for (int i = 0; i < 3; ++i) {
      incident[fill[t[i]]++] = f;
      opposite.emplace(key(t[(i + 1) % 3], t[(i + 2) % 3]), t[i]);
    }
  }
  std::vector<Predictor> out(order.size());
  for (uint32_t i = 0; i < order.size(); ++i) {
    const uint32_t v = order[i];
    Predictor p;
    if (i > 0) {
      p.kind = kPrevious;
      p.a = order[i - 1];
    }
    for (uint32_t k = start[v]; k < start[v + 1] && p.kind != kParallelogram; ++k) {
      const Triangle& t = conn.triangles[incident[k]];
      const int at = t[0] == v ? 0 : t[1] == v ? 1 : 2;
      const uint32_t a = t[(at + 1) % 3], b = t[(at + 2) % 3];
      const bool has_a = rank[a] < i && a != v, has_b = rank[b] < i && b != v;
      if (has_a && has_b) {
        if (p.kind < kEdge) p = {kEdge, a, b, 0};
        auto [lo, hi] = opposite.equal_range(key(a, b));
        for (auto it = lo; it != hi; ++it) {
          const uint32_t c = it->second;
          if (c != v && rank[c] < i) {
            p = {kParallelogram, a, b, c};
            break;
          }
        }
      } else if ((has_a || has_b) && p.kind < kNeighbour) {
        p = {kNeighbour, has_a ? a : b, 0, 0};
      }
    }
    out[i] = p;
  }
  return out;
}

int64_t predict(const Predictor& p, const std::vector<int64_t>& q, int axis, int64_t centre) {
  switch (p.kind) {
    case kFirst:
      return centre;
    case kPrevious:
    case kNeighbour:
      return q[3 * p.a + axis];
    case kEdge:
      return (q[3 * p.a + axis] + q[3 * p.b + axis]) / 2;
    case kParallelogram:
      return q[3 * p.a + axis] + q[3 * p.b + axis] - q[3 * p.c + axis];
    default:
      return centre;
  }
}

struct Grid {
  std::array<float, 3> min{};
  float range = 0;
  int bits = 12;
  double step() const {
    const double levels = std::ldexp(1.0, bits) - 1.0;
    return range > 0 ? static_cast<double>(range) / levels : 1.0;
  }
  int64_t max_level() const { return (int64_t{1} << bits) - 1; }
};

using Models = std::array<std::array<entropy::SIntModel, 3>, kKinds>;

// One frame's geometry (positions in the decoder's numbering).
std::vector<uint8_t> encode_positions(std::span<const float> xyz, const Connectivity& conn,
                                      const std::vector<uint32_t>& order, int bits, ByteWriter& w) {
  const uint32_t n = conn.vertex_count;
  Grid g;
  g.bits = bits;
  std::array<float, 3> max{};
  for (int c = 0; c < 3; ++c) g.min[c] = max[c] = xyz[c];
  for (uint32_t v = 0; v < n; ++v) {
    for (int c = 0; c < 3; ++c) {
      g.min[c] = std::min(g.min[c], xyz[3 * v + c]);
      max[c] = std::max(max[c], xyz[3 * v + c]);
    }
  }
  for (int c = 0; c < 3; ++c) g.range = std::max(g.range, max[c] - g.min[c]);
  for (int c = 0; c < 3; ++c) w.write_le(g.min[c]);
  w.write_le(g.range);
  const double step = g.step();
  std::vector<int64_t> q(3 * static_cast<size_t>(n));
  for (uint32_t v = 0; v < n; ++v) {
    for (int c = 0; c < 3; ++c) {
      const double k = std::round((static_cast<double>(xyz[3 * v + c]) - g.min[c]) / step);
      q[3 * v + c] = std::clamp<int64_t>(static_cast<int64_t>(k), 0, g.max_level());
    }
  }
  const std::vector<Predictor> pred = make_predictors(conn, order);
  Models models;
  entropy::RangeEncoder enc;
  const int64_t centre = int64_t{1} << (bits - 1);
  for (uint32_t i = 0; i < order.size(); ++i) {
    const uint32_t v = order[i];
    for (int c = 0; c < 3; ++c) {
      const int64_t r = q[3 * v + c] - predict(pred[i], q, c, centre);
      models[pred[i].kind][c].encode(enc, static_cast<int32_t>(r));
    }
  }
  return enc.finish();
}

Status decode_positions(ByteReader& r, const Connectivity& conn, const std::vector<uint32_t>& order, int bits,
                        std::span<float> xyz, const std::string& where) {
  Grid g;
  g.bits = bits;
  for (int c = 0; c < 3; ++c) {
    if (!r.read_le(&g.min[c])) return Truncated("{}: truncated", where);
  }
  if (!r.read_le(&g.range)) return Truncated("{}: truncated", where);
  std::span<const uint8_t> stream;
  MESHSEQ_RETURN_IF_ERROR(read_block(r, &stream, where));
  const uint32_t n = conn.vertex_count;
  const std::vector<Predictor> pred = make_predictors(conn, order);
  std::vector<int64_t> q(3 * static_cast<size_t>(n), 0);
  Models models;
  entropy::RangeDecoder dec(stream);
  const int64_t centre = int64_t{1} << (bits - 1);
  for (uint32_t i = 0; i < order.size(); ++i) {
    const uint32_t v = order[i];
    for (int c = 0; c < 3; ++c) {
      int32_t res = 0;
      if (!models[pred[i].kind][c].decode(dec, &res)) return Corrupt("{}: bad residual", where);
      q[3 * v + c] = predict(pred[i], q, c, centre) + res;
    }
  }
  if (!dec.finished_exactly()) return Corrupt("{}: positions stream not consumed exactly", where);
  const double step = g.step();
  for (uint32_t v = 0; v < n; ++v) {
    for (int c = 0; c < 3; ++c) {
      xyz[3 * v + c] = static_cast<float>(g.min[c] + static_cast<double>(q[3 * v + c]) * step);
    }
  }
  return Status();
}

}  // namespace

StatusOr<EncodeReport> tg_encode(const Sequence& s, const TgOptions& o, std::vector<uint8_t>* file,
                                 Correspondence* order) {
  if (o.bits < 1 || o.bits > 24) return InvalidArgument("tg: bits must be 1..24");
  const auto t0 = std::chrono::steady_clock::now();
  const uint32_t n = s.info.vertex_count;
  EncodeReport report;
  report.coder = "tg";
  report.params = fmt::format("bits={}", o.bits);
  ByteWriter w;
  write_magic(w, kMagic);
  w.write_le<uint32_t>(s.info.frame_count);
  w.write_le<uint32_t>(n);
  w.write_le<uint8_t>(static_cast<uint8_t>(o.bits));
  const size_t flags_at = w.size();
  w.write_le<uint8_t>(0);
  std::vector<float> reordered(3 * static_cast<size_t>(n));
  for (uint32_t f = 0; f < s.info.frame_count; ++f) {
    // Everything per frame, as a static coder run on that frame alone.
    connectivity::Method used;
    MESHSEQ_ASSIGN_OR_RETURN(connectivity::Encoded conn,
                             encode_connectivity(s.connectivity, o.connectivity, o.keep_vertex_order, &used));
    report.connectivity_method = connectivity_method_name(used);
    report.connectivity_bytes += conn.bytes.size();
    write_block(w, conn.bytes);
    MESHSEQ_ASSIGN_OR_RETURN(connectivity::Decoded decoded, connectivity::decode(conn.bytes, n));
    std::span<const float> frame = s.frame(f);
    if (!conn.decoded_to_input.empty()) {
      for (uint32_t d = 0; d < n; ++d) {
        for (int c = 0; c < 3; ++c) reordered[3 * d + c] = frame[3 * conn.decoded_to_input[d] + c];
      }
      frame = reordered;
      order->frames.push_back(conn.decoded_to_input);
    }
    std::vector<uint8_t> stream = encode_positions(frame, decoded.connectivity, coding_order(decoded), o.bits, w);
    write_block(w, stream);
  }
  if (!order->frames.empty()) w.patch_le<uint8_t>(flags_at, 1);
  report.bytes = w.size();
  *file = std::move(w.bytes());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

StatusOr<Sequence> tg_decode(std::span<const uint8_t> file, const Correspondence* order, const std::string& name) {
  ByteReader r(file);
  MESHSEQ_RETURN_IF_ERROR(read_magic(r, kMagic, name));
  uint32_t frames = 0, n = 0;
  uint8_t bits = 0, flags = 0;
  if (!r.read_le(&frames) || !r.read_le(&n) || !r.read_le(&bits) || !r.read_le(&flags)) {
    return Truncated("{}: truncated header", name);
  }
  if (bits < 1 || bits > 24 || n == 0 || frames == 0 || frames > r.remaining()) {
    return Corrupt("{}: bad header", name);
  }
  const bool renumbered = flags & 1;
  if (renumbered && (order == nullptr || order->frames.size() != frames)) {
    return InvalidArgument("{}: vertices are renumbered: give the correspondence file (--order)", name);
  }
  Sequence out;
  out.info.frame_count = frames;
  out.info.vertex_count = n;
  out.positions.assign(static_cast<size_t>(frames) * 3 * n, 0.0f);
  std::vector<float> decoded_xyz(3 * static_cast<size_t>(n));
  for (uint32_t f = 0; f < frames; ++f) {
    const std::string where = fmt::format("{}: frame {}", name, f);
    std::span<const uint8_t> conn_bytes;
    MESHSEQ_RETURN_IF_ERROR(read_block(r, &conn_bytes, where));
    MESHSEQ_ASSIGN_OR_RETURN(connectivity::Decoded decoded, connectivity::decode(conn_bytes, n));
    MESHSEQ_RETURN_IF_ERROR(decode_positions(r, decoded.connectivity, coding_order(decoded), bits, decoded_xyz, where));
    std::span<float> dst = out.frame(f);
    if (renumbered) {
      const std::vector<uint32_t>& ids = order->frames[f];
      if (ids.size() != n) return InvalidArgument("{}: correspondence has {} vertices", where, ids.size());
      for (uint32_t d = 0; d < n; ++d) {
        if (ids[d] >= n) return InvalidArgument("{}: correspondence out of range", where);
        for (int c = 0; c < 3; ++c) dst[3 * ids[d] + c] = decoded_xyz[3 * d + c];
      }
      if (f == 0) {
        out.connectivity.vertex_count = n;
        for (const Triangle& t : decoded.connectivity.triangles) {
          out.connectivity.triangles.push_back({ids[t[0]], ids[t[1]], ids[t[2]]});
        }
      }
    } else {
      std::copy(decoded_xyz.begin(), decoded_xyz.end(), dst.begin());
      if (f == 0) out.connectivity = decoded.connectivity;
    }
  }
  if (!r.at_end()) return Corrupt("{}: {} unexpected bytes at the end", name, r.remaining());
  return out;
}

}  // namespace meshseq::rd
