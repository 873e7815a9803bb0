#include "meshseq/codec/compensation.h"

#include <algorithm>

#include "meshseq/codec/quantization.h"
#include "meshseq/core/status.h"
#include "meshseq/entropy/integer_coder.h"

namespace meshseq::codec {
namespace {

using entropy::BitModel;
using entropy::RangeDecoder;
using entropy::RangeEncoder;
using entropy::SIntModel;

// Labels: each vertex's label (in coding order) down a binary tree of
// contexts selected by the previous vertex's label.
int label_bits(uint32_t clusters) {
  int b = 0;
  while ((1u << b) < clusters) ++b;
  return b;
}

struct LabelModel {
  explicit LabelModel(uint32_t clusters) : bits(label_bits(clusters)), nodes(size_t{clusters} << bits) {}
  int bits;
  std::vector<BitModel> nodes;  // [previous label][tree node]
  BitModel* tree(uint32_t previous) { return &nodes[size_t{previous} << bits]; }
};

// Displacement vectors: temporal prediction per cluster and axis. Inside
// the GOF the vectors are positions relative to frame 0, predicted by
// linear extrapolation; the look-ahead vector relative to the last frame
// (LookaheadReference::kLastFrame) is a one-frame motion, predicted by the
// last one-frame motion.
int64_t predict_displacement(const Displacements& d, uint32_t t, uint32_t c, int a, uint32_t gof_frames,
                             bool lookahead_from_last) {
  auto at = [&](uint32_t tt) { return d.sent(tt, c, a); };
  if (t == gof_frames && lookahead_from_last) return t >= 2 ? at(t - 1) - at(t - 2) : 0;
  if (t == 1) return 0;
  return 2 * at(t - 1) - at(t - 2);
}

}  // namespace

std::vector<uint8_t> encode_labels(std::span<const uint8_t> labels, uint32_t clusters,
                                   std::span<const uint32_t> order) {
  RangeEncoder enc;
  LabelModel m(clusters);
  uint32_t previous = 0;
  for (uint32_t i : order) {
    BitModel* tree = m.tree(previous);
    uint32_t node = 1;
    for (int b = m.bits - 1; b >= 0; --b) {
      const int bit = (labels[i] >> b) & 1;
      enc.encode(tree[node], bit);
      node = 2 * node + static_cast<uint32_t>(bit);
    }
    previous = labels[i];
  }
  return enc.finish();
}

bool decode_labels(std::span<const uint8_t> bytes, uint32_t clusters, std::span<const uint32_t> order,
                   std::vector<uint8_t>* labels, StreamFault* fault) {
  RangeDecoder dec(bytes);
  LabelModel m(clusters);
  labels->assign(order.size(), 0);
  uint32_t previous = 0;
  for (uint32_t i : order) {
    BitModel* tree = m.tree(previous);
    uint32_t node = 1;
    for (int b = 0; b < m.bits; ++b) node = 2 * node + static_cast<uint32_t>(dec.decode(tree[node]));
    const uint32_t label = node - (1u << m.bits);
    if (label >= clusters) {
      *fault = {fmt::format("label {} of {} clusters", label, clusters), -1, i, -1};
      return false;
    }
    (*labels)[i] = static_cast<uint8_t>(label);
    previous = label;
  }
  if (!dec.finished_exactly()) *fault = end_fault(dec, bytes.size());
  return dec.finished_exactly();
}

std::vector<uint8_t> encode_displacements(const Displacements& d, uint32_t gof_frames, bool lookahead_from_last) {
  RangeEncoder enc;
  SIntModel models[3];
  for (uint32_t t = 1; t < d.frames; ++t) {
    for (uint32_t c = 0; c < d.clusters; ++c) {
      for (int a = 0; a < 3; ++a) {
        const int64_t p = predict_displacement(d, t, c, a, gof_frames, lookahead_from_last);
        const int64_t v = d.q[(size_t{t} * d.clusters + c) * 3 + static_cast<size_t>(a)];
        models[a].encode(enc, static_cast<int32_t>(v - p));
      }
    }
  }
  return enc.finish();
}

bool decode_displacements(std::span<const uint8_t> bytes, uint32_t gof_frames, bool lookahead_from_last,
                          Displacements* d, StreamFault* fault) {
  RangeDecoder dec(bytes);
  SIntModel models[3];
  for (uint32_t t = 1; t < d->frames; ++t) {
    for (uint32_t c = 0; c < d->clusters; ++c) {
      for (int a = 0; a < 3; ++a) {
        int32_t r = 0;
        const int64_t v = models[a].decode(dec, &r)
                              ? predict_displacement(*d, t, c, a, gof_frames, lookahead_from_last) + r
                              : int64_t{kMaxQuantized} + 1;
        if (v > kMaxQuantized || v < -kMaxQuantized) {
          *fault = {fmt::format("cluster {}'s vector beyond +-2^28", c), t, -1, a};
          return false;
        }
        d->q[(size_t{t} * d->clusters + c) * 3 + static_cast<size_t>(a)] = static_cast<int32_t>(v);
      }
      if (dec.overrun()) {
        *fault = {fmt::format("cluster {}'s vector reads past the stream's end", c), t, -1, -1};
        return false;
      }
    }
  }
  if (!dec.finished_exactly()) *fault = end_fault(dec, bytes.size());
  return dec.finished_exactly();
}

void apply_displacements(std::span<float> frames, size_t stride, std::span<const uint8_t> labels,
                         const Displacements& d, int sign, uint32_t first, uint32_t count) {
  if (d.step == 0.0f) return;  // no compensation: all vectors are zero
  const uint64_t end = std::min<uint64_t>(d.frames, uint64_t{first} + count);
  const size_t vertices = stride / 3;
  std::vector<float> vec(size_t{d.clusters} * 3);
  for (uint64_t t = first; t < end; ++t) {
    for (uint32_t c = 0; c < d.clusters; ++c) {
      for (int a = 0; a < 3; ++a) vec[c * 3 + a] = d.vector(static_cast<uint32_t>(t), c, a);
    }
    float* x = frames.data() + t * stride;
    if (d.clusters == 1) {
      const float v0 = vec[0], v1 = vec[1], v2 = vec[2];
      if (sign < 0) {
        for (size_t i = 0; i < vertices; ++i) x[3 * i] -= v0, x[3 * i + 1] -= v1, x[3 * i + 2] -= v2;
      } else {
        for (size_t i = 0; i < vertices; ++i) x[3 * i] += v0, x[3 * i + 1] += v1, x[3 * i + 2] += v2;
      }
      continue;
    }
    for (size_t i = 0; i < vertices; ++i) {
      const float* v = &vec[size_t{labels[i]} * 3];
      if (sign < 0) {
        x[3 * i] -= v[0], x[3 * i + 1] -= v[1], x[3 * i + 2] -= v[2];
      } else {
        x[3 * i] += v[0], x[3 * i + 1] += v[1], x[3 * i + 2] += v[2];
      }
    }
  }
}

}  // namespace meshseq::codec
