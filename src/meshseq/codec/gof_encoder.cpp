#include "meshseq/codec/gof_encoder.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>

#include "meshseq/codec/compensation_encoder.h"
#include "meshseq/codec/lifting.h"
#include "meshseq/codec/paper_coefficient_coder.h"
#include "meshseq/codec/quantization.h"
#include "meshseq/codec/reconstruction.h"
#include "meshseq/codec/spatial_quantizer.h"
#include "meshseq/core/parallel.h"

namespace meshseq::codec {

GofEncoder::GofEncoder(const FileHeader& header, const Connectivity& connectivity, std::span<const uint32_t> traversal,
                       double quality, unsigned threads)
    : h_(header),
      quality_(quality),
      threads_(threads),
      stride_(size_t{header.vertex_count} * 3),
      graph_(coding_graph_for(header, connectivity, traversal)) {}

GofPayload GofEncoder::prepare(uint32_t index, const GofLayout& layout, HugeVector<float>& frames, Carry& carry) {
  GofPayload g;
  g.index = index;
  g.first_frame = index * h_.gof_size;
  g.frames = layout.frames;
  g.has_lookahead = layout.has_lookahead;
  compensate(g, layout, frames, layout.frames + (layout.has_lookahead ? 1 : 0), carry);
  coefficients_ = frames;
  forward_lifting(coefficients_, stride_, layout);
  return g;
}

AllocationProblem GofEncoder::problem(const GofPayload& g, const GofLayout& layout, const Carry& carry) const {
  AllocationProblem p;
  p.levels = h_.levels;
  p.subbands.resize(3 + 3 * size_t{h_.levels});
  p.min_step = std::max(h_.bbox_diagonal, 1e-30f) * std::exp2(-24.0);
  // LF: spatial differences of the values the chunk codes, in coding order
  // (the geometric differential coding of section 4.1).
  const std::vector<uint32_t> lf = chunk_lf_frames(layout, g.index == 0);
  for (size_t axis = 0; axis < 3; ++axis) {
    double sa = 0, sq = 0, n = 0;
    for (uint32_t t : lf) {
      const float* x = t == layout.frames ? carry.original.data() : coefficients_.data() + size_t{t} * stride_;
      float previous = 0.0f;
      for (uint32_t i : graph_.order) {
        const double d = double{x[3 * size_t{i} + axis]} - previous;
        previous = x[3 * size_t{i} + axis];
        sa += std::abs(d), sq += d * d, n += 1;
      }
    }
    SubbandModel& m = p.subbands[axis];
    m.fit = fit_ggd_from_moments(sa, sq, n);
    m.count = n;
    m.lf = true;
    m.weight = synthesis_weight(h_.levels + 1);
  }
  for (uint32_t j = 1; j <= h_.levels; ++j) {
    for (size_t axis = 0; axis < 3; ++axis) {
      double sa = 0, sq = 0, n = 0;
      for (const HfFrame& f : layout.hf[j - 1]) {
        const float* x = coefficients_.data() + size_t{f.t} * stride_;
        for (size_t i = axis; i < stride_; i += 3) sa += std::abs(x[i]), sq += double{x[i]} * x[i];
        n += static_cast<double>(h_.vertex_count);
      }
      SubbandModel& m = p.subbands[3 + 3 * (j - 1) + axis];
      m.fit = fit_ggd_from_moments(sa, sq, n);
      m.count = n;
      m.weight = synthesis_weight(j);
    }
  }
  if (h_.profile != Profile::kPaper) add_prediction_fits(p, g, layout, carry);
  return p;
}

// The default profile codes residuals of a spatial prediction: the rate
// model is fitted to those of the unquantized values (the neighbour mean for
// HF, the previous LF frame plus the neighbours' mean change for LF; see
// spatial_coder.h), the distortion model stays on the values.
void GofEncoder::add_prediction_fits(AllocationProblem& p, const GofPayload& g, const GofLayout& layout,
                                     const Carry& carry) const {
  const uint32_t n = static_cast<uint32_t>(graph_.order.size());
  auto residual_moments = [&](const float* x, const float* ref, size_t axis, double* sa, double* sq) {
    for (uint32_t j = 0; j < n; ++j) {
      const size_t v = graph_.order[j];
      auto value = [&](size_t u) { return double{x[3 * u + axis]} - (ref ? double{ref[3 * u + axis]} : 0.0); };
      double pred = 0.0;
      const auto nb = graph_.causal(j);
      if (!nb.empty()) {
        for (uint32_t q : nb) pred += value(graph_.order[q]);
        pred /= static_cast<double>(nb.size());
      } else if (!ref && j > 0) {
        pred = value(graph_.order[j - 1]);
      }
      const double e = value(v) - pred;
      *sa += std::abs(e), *sq += e * e;
    }
  };
  const std::vector<uint32_t> lf = chunk_lf_frames(layout, g.index == 0);
  for (size_t axis = 0; axis < 3; ++axis) {
    double sa = 0, sq = 0;
    const float* ref = g.index == 0 ? nullptr : coefficients_.data();  // frame 0 of the GOF
    for (uint32_t t : lf) {
      const float* x = t == layout.frames ? carry.original.data() : coefficients_.data() + size_t{t} * stride_;
      residual_moments(x, ref, axis, &sa, &sq);
      ref = x;
    }
    p.subbands[axis].rate_fit = fit_ggd_from_moments(sa, sq, static_cast<double>(lf.size()) * n);
  }
  for (uint32_t j = 1; j <= h_.levels; ++j) {
    for (size_t axis = 0; axis < 3; ++axis) {
      double sa = 0, sq = 0;
      for (const HfFrame& f : layout.hf[j - 1]) {
        residual_moments(coefficients_.data() + size_t{f.t} * stride_, nullptr, axis, &sa, &sq);
      }
      p.subbands[3 + 3 * (j - 1) + axis].rate_fit =
          fit_ggd_from_moments(sa, sq, static_cast<double>(layout.hf[j - 1].size()) * n);
    }
  }
}

double GofEncoder::side_bits(const GofPayload& g, const GofLayout& layout) const {
  GofPayload probe = g;
  probe.steps.hf.assign(h_.levels, {1.0f, 1.0f, 1.0f});
  probe.q.assign((size_t{layout.frames} + 1) * stride_, 0);
  ByteWriter w;
  append_chunk(w, ChunkType::kGof, encode_gof_payload(probe, layout, h_, graph_, {}, threads_));
  const size_t streams = std::accumulate(probe.hf_bytes.begin(), probe.hf_bytes.end(), probe.lf_bytes);
  return 8.0 * static_cast<double>(w.size() - streams);
}

GofSteps GofEncoder::uniform_steps() const {
  const float step = std::max(h_.bbox_diagonal, 1e-30f) * static_cast<float>(std::exp2(-quality_));
  GofSteps s;
  s.lf = {step, step, step};
  s.hf.assign(h_.levels, {step, step, step});
  return s;
}

CodedGof GofEncoder::code(const GofPayload& prepared, const GofSteps& steps, const GofLayout& layout,
                          const Carry& carry, std::span<const float> originals) const {
  CodedGof c;
  c.payload = prepared;
  c.payload.steps = steps;
  quantize(c.payload, layout, carry);
  const std::span<const float> first_frame =
      prepared.index == 0 ? std::span<const float>() : std::span<const float>(carry.reconstructed);
  c.chunk = framed_chunk(ChunkType::kGof, encode_gof_payload(c.payload, layout, h_, graph_, first_frame, threads_));
  reconstruct(c.payload, layout, carry, c.recon);
  for (size_t i = 0; i < originals.size(); ++i) {
    const double d = double{originals[i]} - c.recon[i];
    c.error += d * d;
  }
  return c;
}

// A step too fine for the decoder's value range (the quantized values
// would be clamped, silently wrong), or not a positive number (an
// unreachable rate target drives the allocation to infinity) is made usable
// (quantization.h, bound_step()).
void GofEncoder::bound_steps(GofPayload& g, const GofLayout& layout, const Carry& carry) const {
  std::vector<const float*> lf;
  for (uint32_t t : chunk_lf_frames(layout, g.index == 0)) {
    lf.push_back(t == layout.frames ? carry.original.data() : coefficients_.data() + size_t{t} * stride_);
  }
  // The default profile's first LF frame refers to frame 0 on the LF grid.
  if (h_.profile != Profile::kPaper && g.index > 0) lf.push_back(carry.reconstructed.data());
  for (size_t a = 0; a < 3; ++a) bound_step(g.steps.lf[a], lf, stride_, a, h_.profile);
  for (uint32_t j = 1; j <= layout.levels; ++j) {
    std::vector<const float*> hf;
    for (const HfFrame& f : layout.hf[j - 1]) hf.push_back(coefficients_.data() + size_t{f.t} * stride_);
    for (size_t a = 0; a < 3; ++a) bound_step(g.steps.hf[j - 1][a], hf, stride_, a, h_.profile);
  }
}

void GofEncoder::quantize(GofPayload& g, const GofLayout& layout, const Carry& carry) const {
  bound_steps(g, layout, carry);
  if (h_.profile == Profile::kPaper) {
    quantize_lf(g, layout, carry);
    for (size_t j = 0; j < layout.hf.size(); ++j) {
      for (const HfFrame& f : layout.hf[j]) quantize_frame(g, frame(coefficients_, f.t), f.t, g.steps.hf[j]);
    }
    return;
  }
  g.q.assign((size_t{layout.frames} + 1) * stride_, 0);
  const std::vector<int32_t> reference =
      g.index == 0 ? std::vector<int32_t>() : to_fixed_point(carry.reconstructed, g.steps.lf);
  // Each stream's DPCM is independent of the others: at once.
  g.predictors.assign(size_t{layout.frames} + 1, Predictors{});
  std::vector<std::vector<SpatialFrame>> streams;
  streams.push_back(lf_spatial_frames(g, layout, stride_, reference, coefficients_.data(), carry.original.data()));
  for (uint32_t j = 1; j <= h_.levels; ++j)
    streams.push_back(hf_spatial_frames(g, layout, j, stride_, coefficients_.data()));
  std::vector<std::function<bool()>> tasks;
  for (size_t k = 0; k < streams.size(); ++k) {
    tasks.push_back([&, k] {
      spatial_quantize(streams[k], graph_, k == 0);
      return true;
    });
  }
  std::vector<double> costs;
  for (size_t k = 0; k < streams.size(); ++k) {
    costs.push_back(stream_work_estimate(static_cast<uint32_t>(k), streams[k].size()));
  }
  run_all(tasks, costs, threads_);
}

void GofEncoder::reconstruct(const GofPayload& g, const GofLayout& layout, const Carry& carry,
                             HugeVector<float>& recon) const {
  recon.assign((size_t{layout.frames} + 1) * stride_, 0.0f);
  reconstruct_gof(layout, g, value_shift(h_), labels(g, carry),
                  g.index == 0 ? std::span<const float>() : std::span<const float>(carry.reconstructed), recon);
}

std::span<const uint8_t> GofEncoder::labels(const GofPayload& g, const Carry& carry) const {
  return g.cluster_mode == ClusterMode::kSingle ? std::span<const uint8_t>() : std::span<const uint8_t>(carry.labels);
}

void GofEncoder::compensate(GofPayload& g, const GofLayout& layout, HugeVector<float>& frames, uint32_t total,
                            Carry& carry) {
  // A fine fixed quantization of the vectors (2^-16 of the bounding-box
  // diagonal): far below any useful coefficient step, and the decoder undoes
  // exactly what the encoder subtracts whatever the step. A first frame of
  // one point (diagonal 0) gives no step: then no compensation, and one
  // cluster, which is what the decoder expects of a chunk without vectors.
  const float step = h_.bbox_diagonal * (1.0f / 65536.0f);
  const bool use = h_.compensation && total > 1 && step > 0.0f;
  std::vector<uint32_t> reference(total, 0);
  if (layout.has_lookahead && h_.lookahead_reference == static_cast<uint8_t>(LookaheadReference::kLastFrame)) {
    reference[layout.frames] = layout.frames - 1;
  }
  const uint32_t clusters = use ? h_.clusters : 1;
  if (clusters > 1) {
    std::vector<uint8_t> labels = cluster_trajectories(frames, stride_, reference, clusters, threads_);
    if (labels == carry.labels) {
      g.cluster_mode = ClusterMode::kPrevious;
    } else {
      g.cluster_mode = ClusterMode::kNew;
      g.labels = labels;
      carry.labels = std::move(labels);
    }
  } else {
    g.cluster_mode = ClusterMode::kSingle;
  }
  if (use) {
    g.displacements = estimate_displacements(frames, stride_, reference, carry.labels, clusters, step);
    g.displacements.lookahead_chained = layout.has_lookahead && reference[layout.frames] != 0;
  } else {
    g.displacements.clusters = 1;
    g.displacements.frames = total;
    g.displacements.step = 0.0f;
    g.displacements.q.assign(size_t{total} * 3, 0);
  }
  // The look-ahead's original stays in the carry (next GOF's frame 0); here
  // it is compensated like the GOF for the transform.
  apply_displacements(frames, stride_, labels(g, carry), g.displacements, -1, 1, total - 1);
}

void GofEncoder::quantize_frame(GofPayload& g, std::span<const float> values, uint32_t t,
                                const std::array<float, 3>& step) const {
  codec::quantize_frame(values, step, g.q.data() + size_t{t} * stride_);
}

std::span<const float> GofEncoder::frame(const HugeVector<float>& frames, uint32_t t) const {
  return std::span<const float>(frames).subspan(size_t{t} * stride_, stride_);
}

void GofEncoder::quantize_lf(GofPayload& g, const GofLayout& layout, const Carry& carry) const {
  g.q.assign((size_t{layout.frames} + 1) * stride_, 0);
  for (uint32_t t : chunk_lf_frames(layout, g.index == 0)) {
    // The look-ahead is coded as read (uncompensated). LF frames are
    // untouched by the (predict-only) transform.
    quantize_frame(g, t == layout.frames ? std::span<const float>(carry.original) : frame(coefficients_, t), t,
                   g.steps.lf);
  }
}

}  // namespace meshseq::codec
