#include "meshseq/codec/gof_coder.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "meshseq/codec/paper_coefficient_coder.h"
#include "meshseq/codec/quantization.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/core/parallel.h"

namespace meshseq::codec {

bool lf_refers_to_first_frame(const FileHeader& header) { return header.profile != Profile::kPaper; }

std::string fault_place(const StreamFault& f, int64_t frame) {
  std::vector<std::string> at;
  if (frame >= 0) at.push_back(fmt::format("frame {}", frame));
  if (f.vertex >= 0) at.push_back(fmt::format("vertex {}", f.vertex));
  if (f.axis >= 0) at.push_back(std::string(1, "xyz"[f.axis]));
  if (at.empty()) at.push_back("its end");
  return fmt::format(" at {}: {}", fmt::join(at, ", "), f.what);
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
  // Per frame: coarser levels have more nonzero coefficients, LF frames the
  // most per frame but few frames (docs/DECISIONS.md, "Stream scheduling
  // estimates").
  const double per_frame = stream == 0 ? 2.3 : 0.8 * std::pow(1.45, static_cast<double>(stream - 1));
  return per_frame * static_cast<double>(frames);
}

std::vector<uint8_t> encode_gof_payload(GofPayload& gof, const GofLayout& layout, const FileHeader& header,
                                        const CodingGraph& graph, std::span<const float> first_frame,
                                        unsigned threads) {
  const std::span<const uint32_t> order = graph.order;
  const bool spatial = header.profile != Profile::kPaper;
  const size_t stride = size_t{header.vertex_count} * 3;
  std::vector<uint8_t> labels;
  if (gof.cluster_mode == ClusterMode::kNew) labels = encode_labels(gof.labels, header.clusters, order);
  const bool from_last = header.lookahead_reference == static_cast<uint8_t>(LookaheadReference::kLastFrame);
  const std::vector<uint8_t> displacements = encode_displacements(gof.displacements, gof.frames, from_last);
  // The LF and HF streams are independent: coded at once.
  const uint32_t streams = 1 + layout.levels;
  std::vector<std::vector<uint8_t>> coded(streams);
  std::vector<std::vector<SpatialFrame>> stream_frames(streams);
  std::vector<int32_t> reference;
  if (spatial) {
    if (gof.predictors.size() != size_t{layout.frames} + 1)
      gof.predictors.assign(size_t{layout.frames} + 1, Predictors{});
    reference = to_fixed_point(first_frame, gof.steps.lf);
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
  gof.label_bytes = labels.size();
  gof.displacement_bytes = displacements.size();
  gof.lf_bytes = coded[0].size();
  gof.hf_bytes.clear();
  for (uint32_t k = 1; k < streams; ++k) gof.hf_bytes.push_back(coded[k].size());
  GofChunk chunk;
  chunk.index = gof.index;
  chunk.first_frame = gof.first_frame;
  chunk.frames = gof.frames;
  chunk.has_lookahead = gof.has_lookahead;
  chunk.steps = gof.steps;
  chunk.cluster_mode = gof.cluster_mode;
  chunk.displacement_step = gof.displacements.step;
  chunk.labels = labels;
  chunk.displacements = displacements;
  chunk.lf = coded[0];
  chunk.hf.assign(coded.begin() + 1, coded.end());
  return serialize_gof_chunk(chunk);
}

StatusOr<std::unique_ptr<GofDecoding>> start_gof_decoding(std::span<const uint8_t> bytes, const FileHeader& header,
                                                          uint32_t expected_index,
                                                          std::span<const uint8_t> previous_labels,
                                                          const CodingGraph& graph, DecodeDepth depth,
                                                          HugeVector<int32_t> storage) {
  MESHSEQ_ASSIGN_OR_RETURN(GofChunk chunk, parse_gof_chunk(bytes, header, expected_index));
  auto d = std::make_unique<GofDecoding>();
  d->payload.q = std::move(storage);
  d->spatial = header.profile != Profile::kPaper;
  d->layout = gof_layout_for(header, expected_index);
  const GofLayout& layout = d->layout;
  GofPayload& g = d->payload;
  g.index = chunk.index;
  g.first_frame = chunk.first_frame;
  g.frames = chunk.frames;
  g.has_lookahead = chunk.has_lookahead;
  g.steps = std::move(chunk.steps);
  g.cluster_mode = chunk.cluster_mode;
  g.displacements.step = chunk.displacement_step;
  const uint32_t clusters = g.cluster_mode == ClusterMode::kSingle ? 1 : header.clusters;
  if (g.cluster_mode == ClusterMode::kPrevious && depth == DecodeDepth::kAll &&
      previous_labels.size() != header.vertex_count) {
    return Corrupt("GOF reuses cluster labels but no earlier GOF sent any");
  }
  g.label_bytes = chunk.labels.size();
  StreamFault fault;
  if (g.cluster_mode == ClusterMode::kNew && depth >= DecodeDepth::kLabels &&
      !decode_labels(chunk.labels, clusters, graph.order, &g.labels, &fault)) {
    return Corrupt("GOF cluster labels corrupt{}", fault_place(fault, -1));
  }
  g.displacements.clusters = clusters;
  g.displacements.frames = layout.frames + (layout.has_lookahead ? 1 : 0);
  g.displacements.lookahead_chained =
      layout.has_lookahead && header.lookahead_reference == static_cast<uint8_t>(LookaheadReference::kLastFrame);
  g.displacements.q.assign(size_t{g.displacements.frames} * clusters * 3, 0);
  g.displacement_bytes = chunk.displacements.size();
  const bool from_last = header.lookahead_reference == static_cast<uint8_t>(LookaheadReference::kLastFrame);
  if (depth == DecodeDepth::kAll &&
      !decode_displacements(chunk.displacements, layout.frames, from_last, &g.displacements, &fault)) {
    return Corrupt("GOF displacement vectors corrupt{}",
                   fault_place(fault, fault.frame >= 0 ? g.first_frame + fault.frame : -1));
  }
  g.lf_bytes = chunk.lf.size();
  d->streams.push_back(chunk.lf);
  for (std::span<const uint8_t> s : chunk.hf) {
    g.hf_bytes.push_back(s.size());
    d->streams.push_back(s);
  }
  if (depth < DecodeDepth::kLowFrequency) {
    d->streams.clear();
    return d;
  }
  // The streams decode independently, into distinct frames.
  const size_t stride = size_t{header.vertex_count} * 3;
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
  reference = to_fixed_point(first_frame, payload.steps.lf);
  frames[0] = lf_spatial_frames(payload, layout, stride, reference, nullptr, nullptr);
}

double GofDecoding::cost(uint32_t k, uint32_t vertex_count) const {
  // Decoding time grows with the stream's bytes and its vertex-frames
  // (docs/DECISIONS.md, "Stream scheduling estimates").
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

bool GofDecoding::decoded() const {
  return std::all_of(ok.begin(), ok.end(), [](uint8_t x) { return x != 0; });
}

StreamFault GofDecoding::diagnose(uint32_t k, const CodingGraph& graph) {
  const size_t stride = payload.q.size() / (size_t{layout.frames} + 1);
  if (spatial) return diagnose_spatial(streams[k], frames[k], graph, k == 0);
  if (k == 0) {
    return diagnose_lf_frames(streams[k], payload.q, stride, chunk_lf_frames(layout, payload.index == 0), graph.order);
  }
  return diagnose_hf_level(streams[k], payload.q, stride, layout.hf[k - 1], graph.order);
}

Status GofDecoding::status(const CodingGraph& graph) {
  for (uint32_t k = 0; k < ok.size(); ++k) {
    if (ok[k]) continue;
    const StreamFault f = diagnose(k, graph);
    // The frame: the stream's frame f.frame, numbered in the sequence.
    int64_t frame = -1;
    if (f.frame >= 0) {
      const size_t i = static_cast<size_t>(f.frame);
      frame = payload.first_frame + (k == 0 ? chunk_lf_frames(layout, payload.index == 0)[i] : layout.hf[k - 1][i].t);
    }
    const std::string stream = k == 0 ? std::string("LF") : fmt::format("HF level {}", k);
    return Corrupt("GOF {} stream corrupt{}", stream, fault_place(f, frame));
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
  if (!run_all(tasks, costs, threads)) MESHSEQ_RETURN_IF_ERROR(d->status(graph));
  return std::move(d->payload);
}

}  // namespace meshseq::codec
