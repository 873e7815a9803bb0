// The vertex permutation, coded in traversal order: decoded vertex d gets
// back its input index from its neighbours decoded before it. Real meshes
// number neighbouring vertices closely (strips, rings, scan lines), so the
// input index of d is often that of an earlier neighbour plus or minus one:
// the coder lists those candidates (unused ones, most recent neighbour first,
// +1 before -1, then the previous vertex's index + 1) and sends a hit flag
// and the candidate's position. On a miss it sends the distance from the
// median of the earlier neighbours' indices, counted in indices not yet
// used (a Fenwick tree), which is shorter than the plain difference.
#include "meshseq/connectivity/permutation_coder.h"

#include <algorithm>
#include <bit>

#include "meshseq/entropy/integer_coder.h"

namespace meshseq::connectivity {
namespace {

constexpr uint32_t kMaxCandidates = 16;

// Counts of unused input indices, for ranks among them.
class UnusedIndices {
 public:
  explicit UnusedIndices(uint32_t n) : tree_(size_t{n} + 1, 0), n_(n) {
    for (uint32_t i = 1; i <= n; ++i) {
      tree_[i] += 1;
      const uint32_t parent = i + (i & (0u - i));
      if (parent <= n) tree_[parent] += tree_[i];
    }
    unused_ = n;
    top_ = std::bit_floor(n == 0 ? 1u : n);
  }
  uint32_t unused() const { return unused_; }
  // Unused indices below x.
  uint32_t rank(uint32_t x) const {
    uint32_t sum = 0;
    for (uint32_t i = x; i > 0; i -= i & (0u - i)) sum += tree_[i];
    return sum;
  }
  // The unused index of rank r (r < unused()).
  uint32_t select(uint32_t r) const {
    uint32_t pos = 0;
    for (uint32_t step = top_; step > 0; step >>= 1) {
      if (pos + step <= n_ && tree_[pos + step] <= r) {
        pos += step;
        r -= tree_[pos];
      }
    }
    return pos;
  }
  void use(uint32_t x) {
    for (uint32_t i = x + 1; i <= n_; i += i & (0u - i)) --tree_[i];
    --unused_;
  }

 private:
  std::vector<uint32_t> tree_;
  uint32_t n_;
  uint32_t unused_ = 0;
  uint32_t top_ = 1;
};

// Neighbours of each decoded vertex with a smaller number (decoded earlier),
// largest first, as compressed rows.
struct EarlierNeighbours {
  std::vector<uint32_t> start;  // V + 1
  std::vector<uint32_t> list;

  explicit EarlierNeighbours(const Connectivity& c) : start(size_t{c.vertex_count} + 1, 0) {
    auto for_each_pair = [&](auto&& f) {
      for (const Triangle& t : c.triangles) {
        for (int k = 0; k < 3; ++k) {
          const uint32_t u = t[k], v = t[(k + 1) % 3];
          if (u < v) f(v, u);
          if (v < u) f(u, v);
        }
      }
    };
    for_each_pair([&](uint32_t later, uint32_t) { ++start[later + 1]; });
    for (size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
    list.resize(start.back());
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for_each_pair([&](uint32_t later, uint32_t earlier) { list[fill[later]++] = earlier; });
    // Each edge is seen from both its faces (more for non-manifold input).
    for (uint32_t v = 0; v < c.vertex_count; ++v) {
      auto first = list.begin() + start[v], last = list.begin() + start[v + 1];
      std::sort(first, last, std::greater<>());
      const auto end = std::unique(first, last);
      std::fill(end, last, kNone);
    }
  }
  static constexpr uint32_t kNone = 0xFFFFFFFFu;
};

inline int which_context(size_t candidates) { return candidates <= 1 ? 0 : candidates <= 4 ? 1 : 2; }

struct Models {
  entropy::BitModel hit[4];        // by the number of earlier neighbours, up to 3
  entropy::TreeModel<4> which[3];  // by the number of candidates: 1, 2-4, more
  entropy::SIntModel distance[2];  // without / with earlier neighbours
};

// The state both sides step through, vertex by vertex.
class PermutationState {
 public:
  explicit PermutationState(const Connectivity& decoded)
      : n_(decoded.vertex_count), neighbours_(decoded), unused_(n_), used_(n_, 0), input_(n_, 0) {}

  // Lists the candidates of vertex d and the fallback prediction.
  void prepare(uint32_t d) {
    candidates_.clear();
    earlier_values_.clear();
    for (uint32_t k = neighbours_.start[d]; k < neighbours_.start[d + 1]; ++k) {
      const uint32_t e = neighbours_.list[k];
      if (e == EarlierNeighbours::kNone) break;
      earlier_values_.push_back(input_[e]);
    }
    for (int sign : {1, -1}) {
      for (uint32_t v : earlier_values_) consider(int64_t{v} + sign);
    }
    if (d > 0) consider(int64_t{input_[d - 1]} + 1);
    if (earlier_values_.empty()) {
      prediction_ = d > 0 ? input_[d - 1] : 0;
    } else {
      std::vector<uint32_t>& s = earlier_values_;
      std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
      prediction_ = s[s.size() / 2];
    }
  }
  int neighbour_context() const { return static_cast<int>(std::min<size_t>(earlier_values_.size(), 3)); }
  const std::vector<uint32_t>& candidates() const { return candidates_; }
  uint32_t prediction_rank() const { return unused_.rank(prediction_); }
  const UnusedIndices& unused() const { return unused_; }
  bool is_used(uint32_t v) const { return used_[v] != 0; }
  void assign(uint32_t d, uint32_t v) {
    input_[d] = v;
    used_[v] = 1;
    unused_.use(v);
  }
  std::vector<uint32_t> take() { return std::move(input_); }

 private:
  void consider(int64_t v) {
    if (v < 0 || v >= n_ || used_[static_cast<size_t>(v)] || candidates_.size() >= kMaxCandidates) return;
    const uint32_t u = static_cast<uint32_t>(v);
    if (std::find(candidates_.begin(), candidates_.end(), u) == candidates_.end()) candidates_.push_back(u);
  }

  uint32_t n_;
  EarlierNeighbours neighbours_;
  UnusedIndices unused_;
  std::vector<uint8_t> used_;
  std::vector<uint32_t> input_;
  std::vector<uint32_t> candidates_;
  std::vector<uint32_t> earlier_values_;
  uint32_t prediction_ = 0;
};

}  // namespace

std::vector<uint8_t> encode_permutation(std::span<const uint32_t> decoded_to_input, const Connectivity& decoded) {
  entropy::RangeEncoder enc;
  Models m;
  PermutationState state(decoded);
  for (uint32_t d = 0; d < decoded.vertex_count; ++d) {
    const uint32_t v = decoded_to_input[d];
    state.prepare(d);
    const auto& cand = state.candidates();
    const int ctx = state.neighbour_context();
    if (!cand.empty()) {
      const auto it = std::find(cand.begin(), cand.end(), v);
      enc.encode(m.hit[ctx], it != cand.end());
      if (it != cand.end()) {
        m.which[which_context(cand.size())].encode(enc, static_cast<uint32_t>(it - cand.begin()));
        state.assign(d, v);
        continue;
      }
    }
    const int64_t distance = int64_t{state.unused().rank(v)} - state.prediction_rank();
    m.distance[ctx > 0].encode(enc, static_cast<int32_t>(distance));
    state.assign(d, v);
  }
  return enc.finish();
}

StatusOr<std::vector<uint32_t>> decode_permutation(std::span<const uint8_t> bytes, const Connectivity& decoded) {
  // Each vertex costs at least one decision (~4.4e-5 bit at the coder's
  // probability floor): more than 2^18 per byte cannot be a real stream.
  if (decoded.vertex_count > (uint64_t{bytes.size()} + 1) << 18) {
    return Corrupt("connectivity: a permutation of {} vertices cannot fit in {} bytes", decoded.vertex_count,
                   bytes.size());
  }
  entropy::RangeDecoder dec(bytes);
  Models m;
  PermutationState state(decoded);
  for (uint32_t d = 0; d < decoded.vertex_count; ++d) {
    state.prepare(d);
    const auto& cand = state.candidates();
    const int ctx = state.neighbour_context();
    if (!cand.empty() && dec.decode(m.hit[ctx])) {
      const uint32_t which = m.which[which_context(cand.size())].decode(dec);
      if (which >= cand.size()) return Corrupt("connectivity: permutation entry {} names no candidate", d);
      state.assign(d, cand[which]);
    } else {
      int32_t distance = 0;
      if (!m.distance[ctx > 0].decode(dec, &distance)) {
        return Corrupt("connectivity: permutation entry {} corrupt", d);
      }
      const int64_t r = int64_t{state.prediction_rank()} + distance;
      if (r < 0 || r >= state.unused().unused()) {
        return Corrupt("connectivity: permutation entry {} is not a free vertex", d);
      }
      state.assign(d, state.unused().select(static_cast<uint32_t>(r)));
    }
    if (dec.overrun()) return Truncated("connectivity: permutation truncated at vertex {}", d);
  }
  if (!dec.finished_exactly()) return Corrupt("connectivity: trailing bytes after the permutation");
  return state.take();
}

}  // namespace meshseq::connectivity
