#include "meshseq/codec/gof_coder.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "meshseq/codec/coefficient_coder.h"
#include "meshseq/codec/lifting.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/core/byte_io.h"
#include "meshseq/core/parallel.h"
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
                   std::vector<uint8_t>* labels) {
  RangeDecoder dec(bytes);
  LabelModel m(clusters);
  labels->assign(order.size(), 0);
  uint32_t previous = 0;
  for (uint32_t i : order) {
    BitModel* tree = m.tree(previous);
    uint32_t node = 1;
    for (int b = 0; b < m.bits; ++b) node = 2 * node + static_cast<uint32_t>(dec.decode(tree[node]));
    const uint32_t label = node - (1u << m.bits);
    if (label >= clusters) return false;
    (*labels)[i] = static_cast<uint8_t>(label);
    previous = label;
  }
  return dec.finished_exactly();
}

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
                          Displacements* d) {
  RangeDecoder dec(bytes);
  SIntModel models[3];
  for (uint32_t t = 1; t < d->frames; ++t) {
    for (uint32_t c = 0; c < d->clusters; ++c) {
      for (int a = 0; a < 3; ++a) {
        int32_t r = 0;
        if (!models[a].decode(dec, &r)) return false;
        const int64_t v = predict_displacement(*d, t, c, a, gof_frames, lookahead_from_last) + r;
        if (v > kMaxQuantized || v < -kMaxQuantized) return false;
        d->q[(size_t{t} * d->clusters + c) * 3 + static_cast<size_t>(a)] = static_cast<int32_t>(v);
      }
      if (dec.overrun()) return false;
    }
  }
  return dec.finished_exactly();
}

void write_stream(ByteWriter& w, const std::vector<uint8_t>& s) {
  w.write_varint(s.size());
  w.write_bytes(s);
}

bool read_stream(ByteReader& r, std::span<const uint8_t>* s) {
  uint64_t n = 0;
  return r.read_varint(&n) && n <= r.remaining() && r.read_span(static_cast<size_t>(n), s);
}

bool valid_step(float s) { return std::isfinite(s) && s > 0.0f && s <= kMaxStep; }

}  // namespace

GofLayout gof_layout_for(const FileHeader& header, uint32_t index) {
  const uint32_t first = index * header.gof_size;
  const uint32_t frames = std::min(header.gof_size, header.frame_count - first);
  const bool lookahead = first + frames < header.frame_count;
  return make_gof_layout(frames, header.levels, lookahead, header.cubic);
}

std::vector<uint32_t> chunk_lf_frames(const GofLayout& layout, bool first_gof) {
  std::vector<uint32_t> out;
  for (uint32_t t : layout.lf) {
    if (t != 0 || first_gof) out.push_back(t);
  }
  if (layout.has_lookahead) out.push_back(layout.frames);
  return out;
}

bool lf_refers_to_first_frame(const FileHeader& header) { return header.profile != Profile::kPaper; }

int value_shift(const FileHeader& header) { return header.profile == Profile::kPaper ? 0 : kFractionBits; }

std::vector<int32_t> lf_reference(std::span<const float> first_frame, const std::array<float, 3>& step) {
  std::vector<int32_t> r(first_frame.size());
  for (size_t i = 0; i < r.size(); ++i) {
    const double k =
        std::nearbyint(static_cast<double>(first_frame[i]) * kFractionOne / static_cast<double>(step[i % 3]));
    r[i] = static_cast<int32_t>(
        std::clamp(k, -static_cast<double>(kMaxSpatialValue), static_cast<double>(kMaxSpatialValue)));
  }
  return r;
}

std::vector<SpatialFrame> lf_spatial_frames(GofPayload& g, const GofLayout& layout, size_t stride,
                                            std::span<const int32_t> reference, const float* input,
                                            const float* lookahead_input) {
  if (g.predictors.size() != size_t{layout.frames} + 1) g.predictors.assign(size_t{layout.frames} + 1, Predictors{});
  std::vector<SpatialFrame> frames;
  const int32_t* ref = reference.empty() ? nullptr : reference.data();
  for (uint32_t t : chunk_lf_frames(layout, g.index == 0)) {
    SpatialFrame f;
    f.values = g.q.data() + size_t{t} * stride;
    f.ref = ref;
    f.predictors = &g.predictors[t];
    if (input) f.input = t == layout.frames ? lookahead_input : input + size_t{t} * stride;
    f.step = g.steps.lf;
    frames.push_back(f);
    ref = f.values;
  }
  return frames;
}

std::vector<SpatialFrame> hf_spatial_frames(GofPayload& g, const GofLayout& layout, uint32_t level, size_t stride,
                                            const float* input) {
  if (g.predictors.size() != size_t{layout.frames} + 1) g.predictors.assign(size_t{layout.frames} + 1, Predictors{});
  std::vector<SpatialFrame> frames;
  const int32_t* ref = nullptr;
  for (const HfFrame& h : layout.hf[level - 1]) {
    SpatialFrame f;
    f.values = g.q.data() + size_t{h.t} * stride;
    f.ref = ref;
    f.predictors = &g.predictors[h.t];
    if (input) f.input = input + size_t{h.t} * stride;
    f.step = g.steps.hf[level - 1];
    frames.push_back(f);
    ref = f.values;
  }
  return frames;
}

double stream_work_estimate(uint32_t stream, size_t frames) {
  // Per frame, measured on samba's decoding: coarser levels have more
  // nonzero coefficients, LF frames the most per frame but few frames.
  const double per_frame = stream == 0 ? 2.3 : 0.8 * std::pow(1.45, static_cast<double>(stream - 1));
  return per_frame * static_cast<double>(frames);
}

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

std::vector<uint8_t> encode_gof_payload(GofPayload& gof, const GofLayout& layout, const FileHeader& header,
                                        const CodingGraph& graph, std::span<const float> first_frame,
                                        unsigned threads) {
  const std::span<const uint32_t> order = graph.order;
  const bool spatial = header.profile != Profile::kPaper;
  ByteWriter w;
  w.write_varint(gof.index);
  w.write_varint(gof.first_frame);
  w.write_varint(gof.frames);
  w.write_le(static_cast<uint8_t>(gof.has_lookahead ? 1 : 0));
  for (float s : gof.steps.lf) w.write_le(s);
  for (const auto& level : gof.steps.hf) {
    for (float s : level) w.write_le(s);
  }
  w.write_le(static_cast<uint8_t>(gof.cluster_mode));
  w.write_le(gof.displacements.step);
  const size_t stride = size_t{header.vertex_count} * 3;
  if (gof.cluster_mode == ClusterMode::kNew) {
    auto s = encode_labels(gof.labels, header.clusters, order);
    gof.label_bytes = s.size();
    write_stream(w, s);
  }
  const bool from_last = header.lookahead_reference == static_cast<uint8_t>(LookaheadReference::kLastFrame);
  {
    auto s = encode_displacements(gof.displacements, gof.frames, from_last);
    gof.displacement_bytes = s.size();
    write_stream(w, s);
  }
  // The LF and HF streams are independent: coded at once.
  const uint32_t streams = 1 + layout.levels;
  std::vector<std::vector<uint8_t>> coded(streams);
  std::vector<std::vector<SpatialFrame>> stream_frames(streams);
  std::vector<int32_t> reference;
  if (spatial) {
    if (gof.predictors.size() != size_t{layout.frames} + 1)
      gof.predictors.assign(size_t{layout.frames} + 1, Predictors{});
    reference = lf_reference(first_frame, gof.steps.lf);
    stream_frames[0] = lf_spatial_frames(gof, layout, stride, reference, nullptr, nullptr);
    for (uint32_t j = 1; j < streams; ++j) stream_frames[j] = hf_spatial_frames(gof, layout, j, stride, nullptr);
  }
  std::vector<std::function<bool()>> tasks;
  for (uint32_t k = 0; k < streams; ++k) {
    tasks.push_back([&, k] {
      if (spatial) {
        coded[k] = encode_spatial(stream_frames[k], graph, k == 0);
      } else if (k == 0) {
        coded[k] = encode_lf_frames(gof.q, stride, chunk_lf_frames(layout, gof.index == 0), order);
      } else {
        coded[k] = encode_hf_level(gof.q, stride, layout.hf[k - 1], order);
      }
      return true;
    });
  }
  std::vector<double> costs(streams);
  for (uint32_t k = 0; k < streams; ++k) {
    costs[k] = stream_work_estimate(k, k == 0 ? layout.lf.size() : layout.hf[k - 1].size());
  }
  run_all(tasks, costs, threads);
  gof.lf_bytes = coded[0].size();
  gof.hf_bytes.clear();
  for (uint32_t k = 0; k < streams; ++k) {
    if (k > 0) gof.hf_bytes.push_back(coded[k].size());
    write_stream(w, coded[k]);
  }
  return std::move(w.bytes());
}

StatusOr<std::unique_ptr<GofDecoding>> start_gof_decoding(std::span<const uint8_t> bytes, const FileHeader& header,
                                                          uint32_t expected_index,
                                                          std::span<const uint8_t> previous_labels,
                                                          const CodingGraph& graph, DecodeDepth depth,
                                                          HugeVector<int32_t> storage) {
  const std::span<const uint32_t> order = graph.order;
  auto d = std::make_unique<GofDecoding>();
  d->payload.q = std::move(storage);
  d->spatial = header.profile != Profile::kPaper;
  GofPayload& g = d->payload;
  ByteReader r(bytes);
  uint64_t index = 0, first = 0, frames = 0;
  uint8_t flags = 0, mode = 0;
  if (!r.read_varint(&index) || !r.read_varint(&first) || !r.read_varint(&frames) || !r.read_le(&flags)) {
    return Corrupt("GOF header truncated");
  }
  const GofLayout layout = gof_layout_for(header, expected_index);
  d->layout = layout;
  if (index != expected_index || first != uint64_t{expected_index} * header.gof_size || frames != layout.frames ||
      flags != (layout.has_lookahead ? 1 : 0)) {
    return Corrupt("GOF {} header says GOF {} (frames {}..+{}), expected frames {}..+{}", expected_index, index, first,
                   frames, uint64_t{expected_index} * header.gof_size, layout.frames);
  }
  g.index = expected_index;
  g.first_frame = static_cast<uint32_t>(first);
  g.frames = layout.frames;
  g.has_lookahead = layout.has_lookahead;
  for (float& s : g.steps.lf) {
    if (!r.read_le(&s)) return Corrupt("GOF steps truncated");
  }
  g.steps.hf.resize(header.levels);
  for (auto& level : g.steps.hf) {
    for (float& s : level) {
      if (!r.read_le(&s)) return Corrupt("GOF steps truncated");
    }
  }
  for (float s : g.steps.lf) {
    if (!valid_step(s)) return Corrupt("GOF LF step {} is not a positive number up to 2^80", s);
  }
  for (const auto& level : g.steps.hf) {
    for (float s : level) {
      if (!valid_step(s)) return Corrupt("GOF HF step {} is not a positive number up to 2^80", s);
    }
  }
  if (!r.read_le(&mode) || !r.read_le(&g.displacements.step)) return Corrupt("GOF cluster mode truncated");
  if (mode > 2) return Corrupt("GOF cluster mode {}", mode);
  g.cluster_mode = static_cast<ClusterMode>(mode);
  if (!std::isfinite(g.displacements.step) || g.displacements.step < 0.0f || g.displacements.step > kMaxStep) {
    return Corrupt("GOF displacement step {} is not 0 or a positive number up to 2^80", g.displacements.step);
  }
  const uint32_t clusters = g.cluster_mode == ClusterMode::kSingle ? 1 : header.clusters;
  if (g.cluster_mode == ClusterMode::kPrevious && depth == DecodeDepth::kAll &&
      previous_labels.size() != header.vertex_count) {
    return Corrupt("GOF reuses cluster labels but no earlier GOF sent any");
  }
  std::span<const uint8_t> s;
  if (g.cluster_mode == ClusterMode::kNew) {
    if (!read_stream(r, &s)) return Truncated("GOF label stream truncated");
    g.label_bytes = s.size();
    if (depth >= DecodeDepth::kLabels && !decode_labels(s, clusters, order, &g.labels)) {
      return Corrupt("GOF cluster labels corrupt");
    }
  }
  g.displacements.clusters = clusters;
  g.displacements.frames = layout.frames + (layout.has_lookahead ? 1 : 0);
  g.displacements.lookahead_chained =
      layout.has_lookahead && header.lookahead_reference == static_cast<uint8_t>(LookaheadReference::kLastFrame);
  g.displacements.q.assign(size_t{g.displacements.frames} * clusters * 3, 0);
  if (!read_stream(r, &s)) return Truncated("GOF displacement stream truncated");
  g.displacement_bytes = s.size();
  const bool from_last = header.lookahead_reference == static_cast<uint8_t>(LookaheadReference::kLastFrame);
  if (depth == DecodeDepth::kAll && !decode_displacements(s, layout.frames, from_last, &g.displacements)) {
    return Corrupt("GOF displacement vectors corrupt");
  }
  const size_t stride = size_t{header.vertex_count} * 3;
  if (!read_stream(r, &s)) return Truncated("GOF LF stream truncated");
  g.lf_bytes = s.size();
  d->streams.push_back(s);
  for (uint32_t j = 0; j < header.levels; ++j) {
    if (!read_stream(r, &s)) return Truncated("GOF HF level {} stream truncated", j + 1);
    g.hf_bytes.push_back(s.size());
    d->streams.push_back(s);
  }
  if (!r.at_end()) return Corrupt("GOF chunk has {} trailing bytes", r.remaining());
  if (depth < DecodeDepth::kLowFrequency) {
    d->streams.clear();
    return d;
  }
  // The streams decode independently, into distinct frames.
  if (depth != DecodeDepth::kAll) d->streams.resize(1);
  g.q.assign((size_t{layout.frames} + 1) * stride, 0);
  g.predictors.assign(size_t{layout.frames} + 1, Predictors{});
  d->ok.assign(d->streams.size(), 0);
  if (d->spatial) {
    d->frames.resize(d->streams.size());
    for (uint32_t j = 1; j < d->streams.size(); ++j) d->frames[j] = hf_spatial_frames(g, layout, j, stride, nullptr);
  }
  return d;
}

void GofDecoding::set_first_frame(std::span<const float> first_frame) {
  if (!spatial || streams.empty()) return;
  const size_t stride = payload.q.size() / (size_t{layout.frames} + 1);
  reference = lf_reference(first_frame, payload.steps.lf);
  frames[0] = lf_spatial_frames(payload, layout, stride, reference, nullptr, nullptr);
}

double GofDecoding::cost(uint32_t k, uint32_t vertex_count) const {
  // Decoding time grows with the stream's bytes and its vertex-frames
  // (measured on samba: about 5 vertex-frames per byte).
  const size_t frame_count = k == 0 ? chunk_lf_frames(layout, payload.index == 0).size() : layout.hf[k - 1].size();
  return 5.0 * static_cast<double>(streams[k].size()) + static_cast<double>(frame_count) * vertex_count;
}

bool GofDecoding::decode(uint32_t k, const CodingGraph& graph, SpatialScratch* scratch) {
  const size_t stride = payload.q.size() / (size_t{layout.frames} + 1);
  if (spatial) {
    ok[k] = decode_spatial(streams[k], frames[k], graph, k == 0, scratch);
  } else if (k == 0) {
    ok[k] = decode_lf_frames(streams[k], payload.q, stride, chunk_lf_frames(layout, payload.index == 0), graph.order);
  } else {
    ok[k] = decode_hf_level(streams[k], payload.q, stride, layout.hf[k - 1], graph.order);
  }
  return ok[k] != 0;
}

Status GofDecoding::status() const {
  if (!ok.empty() && !ok[0]) return Corrupt("GOF LF stream corrupt");
  for (uint32_t k = 1; k < ok.size(); ++k) {
    if (!ok[k]) return Corrupt("GOF HF level {} stream corrupt", k);
  }
  return {};
}

StatusOr<GofPayload> decode_gof_payload(std::span<const uint8_t> bytes, const FileHeader& header,
                                        uint32_t expected_index, std::span<const uint8_t> previous_labels,
                                        const CodingGraph& graph, std::span<const float> first_frame, DecodeDepth depth,
                                        unsigned threads) {
  MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<GofDecoding> d,
                           start_gof_decoding(bytes, header, expected_index, previous_labels, graph, depth));
  d->set_first_frame(first_frame);
  std::vector<std::function<bool()>> tasks;
  std::vector<double> costs;
  for (uint32_t k = 0; k < d->streams.size(); ++k) {
    tasks.push_back([&, k] { return d->decode(k, graph); });
    costs.push_back(d->cost(k, header.vertex_count));
  }
  if (!run_all(tasks, costs, threads)) MESHSEQ_RETURN_IF_ERROR(d->status());
  return std::move(d->payload);
}

void reconstruct_gof(const GofLayout& layout, const GofPayload& gof, int shift, std::span<const uint8_t> labels,
                     std::span<const float> first_frame, std::span<float> out) {
  const size_t stride = out.size() / (size_t{layout.frames} + 1);
  auto dequantize_frame = [&](uint32_t t, const std::array<float, 3>& step) {
    const int32_t* q = gof.q.data() + size_t{t} * stride;
    float* x = out.data() + size_t{t} * stride;
    for (size_t i = 0; i < stride; i += 3) {
      for (size_t a = 0; a < 3; ++a) x[i + a] = dequantize(q[i + a], step[a], shift);
    }
  };
  for (uint32_t t : layout.lf) {
    if (t == 0 && !first_frame.empty()) {
      std::copy(first_frame.begin(), first_frame.end(), out.begin());
    } else {
      dequantize_frame(t, gof.steps.lf);
    }
  }
  for (size_t j = 0; j < layout.hf.size(); ++j) {
    for (const HfFrame& f : layout.hf[j]) dequantize_frame(f.t, gof.steps.hf[j]);
  }
  if (layout.has_lookahead) {
    // The look-ahead is coded uncompensated; the transform needs it
    // compensated like the GOF.
    dequantize_frame(layout.frames, gof.steps.lf);
    apply_displacements(out, stride, labels, gof.displacements, -1, layout.frames, 1);
  }
  inverse_lifting(out, stride, layout);
  apply_displacements(out, stride, labels, gof.displacements, +1, 1, layout.frames - 1);
  if (layout.has_lookahead) {
    // Back to the decoded next frame 0, exactly as the next GOF will use it.
    dequantize_frame(layout.frames, gof.steps.lf);
  }
}

}  // namespace meshseq::codec
