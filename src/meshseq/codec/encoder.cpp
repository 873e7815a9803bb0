#include "meshseq/codec/encoder.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "meshseq/codec/format/model_chunk.h"
#include "meshseq/codec/gof_coder.h"
#include "meshseq/codec/gof_encoder.h"
#include "meshseq/codec/quantization.h"
#include "meshseq/codec/rate/rate_controller.h"
#include "meshseq/core/file.h"
#include "meshseq/metrics/metrics.h"

namespace meshseq::codec {
namespace {

// Frames of a source with its vertices renumbered: vertex d of the view is
// vertex order[d] of the source.
class PermutedSource final : public FrameSource {
 public:
  PermutedSource(FrameSource& source, std::vector<uint32_t> order)
      : source_(source), order_(std::move(order)), buffer_(source.info().floats_per_frame()) {}
  const SequenceInfo& info() const override { return source_.info(); }
  const Connectivity* connectivity() const override { return nullptr; }
  Status read_frame(uint32_t index, std::span<float> xyz) override {
    MESHSEQ_RETURN_IF_ERROR(source_.read_frame(index, buffer_));
    for (size_t d = 0; d < order_.size(); ++d) {
      for (size_t a = 0; a < 3; ++a) xyz[3 * d + a] = buffer_[3 * size_t{order_[d]} + a];
    }
    return {};
  }

 private:
  FrameSource& source_;
  std::vector<uint32_t> order_;
  std::vector<float> buffer_;
};

// The source's frames, refused (LimitExceeded) when a coordinate is beyond
// the codec's range, +-kMaxCoordinate (quantization.h).
class RangeCheckedSource final : public FrameSource {
 public:
  explicit RangeCheckedSource(FrameSource& source) : source_(source) {}
  const SequenceInfo& info() const override { return source_.info(); }
  const Connectivity* connectivity() const override { return source_.connectivity(); }
  Status read_frame(uint32_t index, std::span<float> xyz) override {
    MESHSEQ_RETURN_IF_ERROR(source_.read_frame(index, xyz));
    for (size_t i = 0; i < xyz.size(); ++i) {
      if (!std::isfinite(xyz[i])) {
        return InvalidArgument("frame {}: vertex {}: coordinate {} is not finite", index, i / 3, xyz[i]);
      }
      if (std::fabs(double{xyz[i]}) > kMaxCoordinate) {
        return LimitExceeded("frame {}: vertex {}: coordinate {} is beyond the codec's range (+-2^64)", index, i / 3,
                             xyz[i]);
      }
    }
    return {};
  }

 private:
  FrameSource& source_;
};

std::unique_ptr<FrameSource> make_permuted_source(FrameSource& source, std::vector<uint32_t> order) {
  return std::make_unique<PermutedSource>(source, std::move(order));
}

class MemorySink final : public ByteSink {
 public:
  explicit MemorySink(std::vector<uint8_t>* bytes) : bytes_(bytes) {}
  Status write(std::span<const uint8_t> bytes) override {
    bytes_->insert(bytes_->end(), bytes.begin(), bytes.end());
    return {};
  }

 private:
  std::vector<uint8_t>* bytes_;
};

float bbox_diagonal(std::span<const float> frame) {
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < frame.size(); i += 3) {
    for (size_t a = 0; a < 3; ++a) lo[a] = std::min(lo[a], frame[i + a]), hi[a] = std::max(hi[a], frame[i + a]);
  }
  double d = 0;
  for (size_t a = 0; a < 3; ++a) d += double(hi[a] - lo[a]) * double(hi[a] - lo[a]);
  return static_cast<float>(std::sqrt(d));
}

// Sum of squared deviations of a frame from its per-axis mean (the
// denominator of the KG error).
double frame_spread(std::span<const float> f) {
  double mean[3] = {0, 0, 0};
  const size_t n = f.size() / 3;
  for (size_t i = 0; i < n; ++i) {
    for (size_t a = 0; a < 3; ++a) mean[a] += f[3 * i + a];
  }
  for (double& m : mean) m /= static_cast<double>(n);
  double s = 0;
  for (size_t i = 0; i < n; ++i) {
    for (size_t a = 0; a < 3; ++a) s += (f[3 * i + a] - mean[a]) * (f[3 * i + a] - mean[a]);
  }
  return s;
}

double squared_error(std::span<const float> a, std::span<const float> b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (double{a[i]} - b[i]) * (double{a[i]} - b[i]);
  return s;
}

// Reads the frames of one GOF after another: frame 0 is the look-ahead of the
// previous GOF, read once.
class GofReader {
 public:
  GofReader(FrameSource& source, const FileHeader& h) : source_(source), h_(h), stride_(size_t{h.vertex_count} * 3) {}

  // Fills `frames` ((n + 1) x 3V, look-ahead included) and `originals` (the
  // n frames of the GOF) for GOF g, and the carry's next frame 0.
  Status read(uint32_t g, const GofLayout& layout, Carry& carry, HugeVector<float>& frames,
              HugeVector<float>& originals) {
    if (g == 0) {
      carry.original.resize(stride_);
      MESHSEQ_RETURN_IF_ERROR(source_.read_frame(0, carry.original));
    }
    const uint32_t first = g * h_.gof_size;
    frames.assign((size_t{layout.frames} + 1) * stride_, 0.0f);
    std::copy(carry.original.begin(), carry.original.end(), frames.begin());
    const uint32_t count = layout.frames + (layout.has_lookahead ? 1 : 0);
    for (uint32_t t = 1; t < count; ++t) {
      MESHSEQ_RETURN_IF_ERROR(
          source_.read_frame(first + t, std::span<float>(frames).subspan(size_t{t} * stride_, stride_)));
    }
    const auto end_of_gof = frames.begin() + static_cast<std::ptrdiff_t>(size_t{layout.frames} * stride_);
    originals.assign(frames.begin(), end_of_gof);
    if (layout.has_lookahead) carry.original.assign(end_of_gof, frames.end());
    return {};
  }

  double spread(const HugeVector<float>& originals) const {
    double s = 0;
    for (size_t o = 0; o < originals.size(); o += stride_)
      s += frame_spread(std::span<const float>(originals).subspan(o, stride_));
    return s;
  }

 private:
  FrameSource& source_;
  const FileHeader& h_;
  size_t stride_;
};

FileHeader make_header(const SequenceInfo& info, const EncoderOptions& options) {
  FileHeader h;
  h.frame_count = info.frame_count;
  h.vertex_count = info.vertex_count;
  h.frame_rate = info.frame_rate;
  h.start_time = info.start_time;
  h.gof_size = options.gof == 0 ? info.frame_count : std::min(options.gof, info.frame_count);
  h.levels = static_cast<uint8_t>(options.levels);
  h.clusters = static_cast<uint8_t>(options.clusters.value_or(options.profile == Profile::kPaper ? 4 : 1));
  h.profile = options.profile;
  h.compensation = options.compensation;
  h.lookahead_reference = static_cast<uint8_t>(options.lookahead.value_or(LookaheadReference::kLastFrame));
  h.cubic = options.cubic.value_or(options.profile != Profile::kPaper);
  return h;
}

// An error that falls by less than this many octaves per octave of the
// multiplier, over at least one octave, has reached a floor (at high
// resolution it falls by about one; over shorter moves the attempts' noise
// decides).
constexpr double kErrorFloorElasticity = 0.25;

// `problem`: the one the kept attempt was allocated on (its rate corrections
// included).
void report_subbands(uint32_t g, const AllocationProblem& problem, const GofPayload& payload, const Allocation& a,
                     EncodeResult& result) {
  for (size_t b = 0; b < problem.subbands.size(); ++b) {
    const SubbandModel& m = problem.subbands[b];
    SubbandReport s;
    s.gof = g;
    s.level = b < 3 ? 0 : static_cast<uint32_t>(1 + (b - 3) / 3);
    s.axis = static_cast<uint32_t>(b % 3);
    s.sigma = m.fit.sigma;
    s.shape = m.fit.shape;
    if (m.rate_fit) s.rate_sigma = m.rate_fit->sigma, s.rate_shape = m.rate_fit->shape;
    s.step = s.level == 0 ? payload.steps.lf[s.axis] : payload.steps.hf[s.level - 1][s.axis];
    s.predicted_bits = a.subband_bits[b];
    s.correction = m.correction;
    result.report.model.push_back(s);
  }
}

}  // namespace

namespace {

StatusOr<EncodeResult> encode_unguarded(FrameSource& unchecked_source, ByteSink& out, const EncoderOptions& options,
                                        FrameSink* reconstruction) {
  const auto start = std::chrono::steady_clock::now();
  MESHSEQ_RETURN_IF_ERROR(validate(options));
  RangeCheckedSource source(unchecked_source);
  const SequenceInfo& info = source.info();
  if (info.frame_count == 0 || info.vertex_count == 0) {
    return InvalidArgument("nothing to encode: {} frames x {} vertices", info.frame_count, info.vertex_count);
  }
  const size_t stride = info.floats_per_frame();
  FileHeader h = make_header(info, options);
  {
    std::vector<float> first(stride);
    MESHSEQ_RETURN_IF_ERROR(source.read_frame(0, first));
    h.bbox_diagonal = bbox_diagonal(first);
  }

  Connectivity no_faces{info.vertex_count, {}};
  const Connectivity& conn = source.connectivity() ? *source.connectivity() : no_faces;
  h.face_count = static_cast<uint32_t>(conn.triangles.size());
  connectivity::EncodeOptions conn_options;
  conn_options.method = options.connectivity_method;
  conn_options.keep_vertex_order = options.keep_vertex_order;
  MESHSEQ_ASSIGN_OR_RETURN(connectivity::Encoded conn_bytes, connectivity::encode(conn, conn_options));
  // Without the permutation the decoder's vertices come in the coder's
  // order: every frame is coded in that order too.
  std::unique_ptr<FrameSource> reordered;
  if (!conn_bytes.decoded_to_input.empty()) reordered = make_permuted_source(source, conn_bytes.decoded_to_input);
  FrameSource& frames_in = reordered ? *reordered : source;
  // The coding graph must be the decoder's: built from the connectivity as
  // decoded (its face order is the coder's, not the input's).
  auto decoded_conn = connectivity::decode(conn_bytes.bytes, info.vertex_count);
  if (!decoded_conn.ok()) return Internal("connectivity does not decode: {}", decoded_conn.status().message());
  // Coding the geometry in the Touma-Gotsman traversal's order: 0.5-4 % fewer
  // bits than breadth-first in the default profile, 1-20 % than the index
  // order in the paper's coder (docs/DECISIONS.md); the paper profile keeps
  // the paper's index order unless asked.
  h.traversal_order = options.traversal_order.value_or(options.profile != Profile::kPaper) &&
                      decoded_conn->traversal_order.size() == info.vertex_count;

  EncodeResult result;
  ContainerWriter file(out);
  MESHSEQ_RETURN_IF_ERROR(file.begin(h, conn_bytes.bytes));
  PartBits& bits = result.report.parts;
  bits.connectivity = 8 * conn_bytes.symbol_bytes;
  bits.permutation = 8 * conn_bytes.permutation_bytes;
  bits.hf.assign(h.levels, 0);

  const uint32_t gofs = h.gof_count();
  const bool controlled = options.target_bpvf || options.target_kg;
  // The default profile plans the whole sequence first (rate/rate_controller.h);
  // a single GOF needs no plan.
  const bool paper = h.profile == Profile::kPaper;
  const bool two_pass = options.rate_plan == RatePlan::kAuto ? !paper : options.rate_plan == RatePlan::kSequence;
  RateController rate(h, options.target_bpvf, options.target_kg, two_pass && gofs > 1);
  // The paper's allocation chooses every subband's step; the default
  // profile's scales one step by the synthesis weights (rate/allocation.h).
  auto allocation_at = [paper](const AllocationProblem& problem) -> AllocationAt {
    if (paper) return [&problem](double lambda) { return allocate_for_lambda(problem, lambda); };
    return [&problem](double lambda) { return allocate_weighted(problem, lambda); };
  };
  // The 'M' chunk's size is known in advance: part of the --bpvf budget.
  const bool rate_fits = !paper;
  const uint64_t model_bytes = options.keep_model ? model_chunk_bytes(gofs, h.levels, rate_fits) : 0;
  rate.start(file.bytes(), model_bytes);
  HugeVector<float> frames, originals, recon, attempt_recon;
  if (controlled && rate.two_pass()) {
    GofReader reader(frames_in, h);
    GofEncoder gof_encoder(h, decoded_conn->connectivity, decoded_conn->traversal_order, options.quality,
                           options.threads);
    Carry carry;
    for (uint32_t g = 0; g < gofs; ++g) {
      const GofLayout layout = gof_layout_for(h, g);
      MESHSEQ_RETURN_IF_ERROR(reader.read(g, layout, carry, frames, originals));
      // No reconstruction in this pass: frame 0 is taken as read.
      carry.reconstructed.assign(originals.begin(), originals.begin() + static_cast<std::ptrdiff_t>(stride));
      GofPayload payload = gof_encoder.prepare(g, layout, frames, carry);
      const AllocationProblem problem = gof_encoder.problem(payload, layout, carry);
      const double side_bits = gof_encoder.side_bits(payload, layout);
      const AllocationAt at = allocation_at(problem);
      rate.add_to_plan(at, side_bits, reader.spread(originals));
      // Calibrate this GOF's curves: code it once.
      const Allocation a = at(rate.calibration_lambda());
      payload.steps = a.steps;
      gof_encoder.quantize(payload, layout, carry);
      ByteWriter c;
      append_chunk(c, ChunkType::kGof,
                   encode_gof_payload(payload, layout, h, gof_encoder.graph(),
                                      g == 0 ? std::span<const float>() : std::span<const float>(carry.reconstructed),
                                      options.threads));
      gof_encoder.reconstruct(payload, layout, carry, recon);
      rate.calibrate(a.lambda, 8.0 * static_cast<double>(c.size()) - side_bits,
                     squared_error(originals, std::span<const float>(recon).first(originals.size())));
    }
    rate.plan();
  }

  ErrorAccumulator error(h.vertex_count);
  GofReader reader(frames_in, h);
  GofEncoder gof_encoder(h, decoded_conn->connectivity, decoded_conn->traversal_order, options.quality,
                         options.threads);
  Carry carry;
  for (uint32_t g = 0; g < gofs; ++g) {
    const GofLayout layout = gof_layout_for(h, g);
    MESHSEQ_RETURN_IF_ERROR(reader.read(g, layout, carry, frames, originals));
    const double spread = reader.spread(originals);
    auto gof_error = [&](const HugeVector<float>& rec) {
      return squared_error(originals, std::span<const float>(rec).first(originals.size()));
    };

    GofPayload payload = gof_encoder.prepare(g, layout, frames, carry);
    const std::span<const float> first_frame =
        g == 0 ? std::span<const float>() : std::span<const float>(carry.reconstructed);
    ByteWriter chunk;
    double chunk_error = 0.0;
    if (!controlled) {
      gof_encoder.set_uniform_steps(payload);
      gof_encoder.quantize(payload, layout, carry);
      append_chunk(chunk, ChunkType::kGof,
                   encode_gof_payload(payload, layout, h, gof_encoder.graph(), first_frame, options.threads));
      gof_encoder.reconstruct(payload, layout, carry, recon);
      chunk_error = gof_error(recon);
      ++result.attempts;
    } else {
      const AllocationProblem problem = gof_encoder.problem(payload, layout, carry);
      const double side_bits = gof_encoder.side_bits(payload, layout);
      const bool last = g + 1 == gofs;
      const double target = rate.target(g, side_bits, spread);
      // The attempt closest to the target, and (error targets) the one of
      // least D + lambda R at the multiplier of the GOFs before (two-pass:
      // the planned one), kept when the target proves out of reach.
      struct Kept {
        GofPayload payload;
        Allocation allocation;
        AllocationProblem problem;
        ByteWriter chunk;
        HugeVector<float> recon;
        double error = 0.0;
      };
      std::optional<Kept> closest, cheapest;
      double best_miss = INFINITY, best_cost = INFINITY;
      double lambda_ref = g > 0 || rate.two_pass() ? rate.lambda_hint() : 0.0;
      bool out_of_reach = false;
      // First attempt from the models; then the multiplier is corrected on
      // what the attempts actually gave (Newton with the model's slope, then
      // the secant through the last two, and once two attempts bracket the
      // target, the secant inside the bracket, kept away from its ends),
      // which converges whatever the models' bias on this GOF. From the
      // second attempt on the rate corrections stay those learnt from the
      // first, so that the attempts share one mapping from multiplier to
      // steps and a bracket stays a bracket.
      std::vector<std::pair<double, double>> tried;  // (log2 lambda, log2 actual)
      std::optional<AllocationProblem> frozen;
      const double log_target = std::log2(std::max(target, 1e-300));
      for (int attempt = 0; attempt < RateController::kMaxAttemptsLast; ++attempt) {
        GofPayload trial = payload;
        if (attempt == 1) frozen = rate.with_corrections(problem);
        const AllocationProblem corrected = frozen ? *frozen : rate.with_corrections(problem);
        const AllocationAt at = allocation_at(corrected);
        Allocation a;
        if (tried.empty()) {
          a = rate.allocate(at, target, side_bits);
        } else if (out_of_reach) {
          a = at(lambda_ref);
        } else {
          const auto value = [&](const Allocation& x) { return rate.rate_mode() ? x.bits + side_bits : x.distortion; };
          // The bracket among the attempts with the frozen mapping: the
          // latest attempt on either side of the target (once there is a
          // bracket every attempt falls inside it, so this is the tightest).
          std::optional<std::pair<double, double>> under, over;
          for (size_t k = 1; k < tried.size(); ++k) (tried[k].second < log_target ? under : over) = tried[k];
          double next;
          if (under && over && under->first != over->first) {
            const double f = (log_target - under->second) / (over->second - under->second);
            next = under->first + std::clamp(f, 0.1, 0.9) * (over->first - under->first);
          } else {
            double slope;
            if (tried.size() == 1) {
              const double l0 = tried[0].first;
              slope = (std::log2(std::max(value(at(std::exp2(l0 + 0.5))), 1e-300)) -
                       std::log2(std::max(value(at(std::exp2(l0 - 0.5))), 1e-300)));
            } else {
              const auto& [l1, v1] = tried[tried.size() - 2];
              const auto& [l2, v2] = tried.back();
              slope = l2 != l1 ? (v2 - v1) / (l2 - l1) : 0.0;
            }
            if (rate.rate_mode() ? slope >= -1e-3 : slope <= 1e-3) slope = rate.rate_mode() ? -0.3 : 1.0;
            next = tried.back().first + std::clamp((log_target - tried.back().second) / slope, -8.0, 8.0);
          }
          a = at(std::exp2(next));
        }
        trial.steps = a.steps;
        gof_encoder.quantize(trial, layout, carry);
        ByteWriter c;
        append_chunk(c, ChunkType::kGof,
                     encode_gof_payload(trial, layout, h, gof_encoder.graph(), first_frame, options.threads));
        gof_encoder.reconstruct(trial, layout, carry, attempt_recon);
        const double err = gof_error(attempt_recon);
        ++result.attempts;
        rate.learn(a, trial, err);
        const double actual = rate.rate_mode() ? 8.0 * static_cast<double>(c.size()) : err;
        tried.push_back({std::log2(a.lambda), std::log2(std::max(actual, 1e-300))});
        if (lambda_ref <= 0.0) lambda_ref = a.lambda;
        const double cost = err + lambda_ref * 8.0 * static_cast<double>(c.size());
        const bool is_closest = std::abs(actual - target) < best_miss;
        const bool is_cheapest = !rate.rate_mode() && cost < best_cost;
        if (is_closest || is_cheapest) {
          Kept k{std::move(trial), a, corrected, std::move(c), attempt_recon, err};
          if (is_closest && is_cheapest) cheapest = k;
          if (is_closest) {
            best_miss = std::abs(actual - target);
            closest = std::move(k);
          } else {
            cheapest = std::move(k);
          }
          if (is_cheapest) best_cost = cost;
        }
        if (rate.acceptable(actual, target, last) || out_of_reach) break;
        // An error target out of reach: the error stays above it and hardly
        // falls with the multiplier (a floor that finer steps cannot lower:
        // the last GOF of a sequence whose length is not a multiple of 2^L
        // has no LF frame of its own, and its frame 0 keeps the error of the
        // previous chunk's LF step, which the open-loop prediction spreads to
        // every frame). Finer steps would only spend bits (samba --kg 2: 2.4
        // of the file's 3.1 Mbit in its last 15 frames).
        if (!rate.rate_mode() && tried.size() >= 2) {
          const auto& [l1, v1] = tried[tried.size() - 2];
          const auto& [l2, v2] = tried.back();
          if (v1 > log_target && v2 > log_target && l1 - l2 >= 1.0 && v1 - v2 < kErrorFloorElasticity * (l1 - l2)) {
            // One more attempt at the reference multiplier (unless one was
            // near it), then the cheapest of all.
            out_of_reach = true;
            bool near = false;
            for (const auto& t : tried) near = near || std::abs(t.first - std::log2(lambda_ref)) < 0.25;
            if (near) break;
            continue;
          }
        }
        // Other GOFs stop after kMaxAttempts unless they missed by far.
        if (!last && attempt + 1 >= RateController::kMaxAttempts && best_miss <= RateController::kFarMiss * target) {
          break;
        }
      }
      Kept& kept = out_of_reach && cheapest ? *cheapest : *closest;
      payload = std::move(kept.payload);
      chunk = std::move(kept.chunk);
      recon.swap(kept.recon);
      chunk_error = kept.error;
      report_subbands(g, kept.problem, payload, kept.allocation, result);
    }
    rate.commit(8.0 * static_cast<double>(chunk.size()), spread, chunk_error);
    MESHSEQ_RETURN_IF_ERROR(file.add_gof(chunk.bytes()));

    GofReport gof;
    gof.first_frame = payload.first_frame;
    gof.frames = payload.frames;
    gof.bytes = chunk.size();
    gof.steps = payload.steps;
    gof.compensation_bytes = payload.label_bytes + payload.displacement_bytes;
    gof.lf_bytes = payload.lf_bytes;
    gof.hf_bytes.assign(payload.hf_bytes.begin(), payload.hf_bytes.end());
    bits.compensation += 8 * gof.compensation_bytes;
    bits.lf += 8 * gof.lf_bytes;
    for (size_t j = 0; j < gof.hf_bytes.size(); ++j) bits.hf[j] += 8 * gof.hf_bytes[j];
    result.report.gofs.push_back(std::move(gof));

    for (uint32_t t = 0; t < layout.frames; ++t) {
      std::span<const float> rec(recon.data() + size_t{t} * stride, stride);
      error.add_frame(std::span<const float>(originals).subspan(size_t{t} * stride, stride), rec);
      if (reconstruction) MESHSEQ_RETURN_IF_ERROR(reconstruction->write_frame(rec));
    }
    if (layout.has_lookahead) {
      carry.reconstructed.assign(recon.begin() + static_cast<std::ptrdiff_t>(size_t{layout.frames} * stride),
                                 recon.end());
    }
    if (options.progress) options.progress(g * h.gof_size + layout.frames, h.frame_count);
  }

  std::optional<std::vector<uint8_t>> model;
  if (options.keep_model) model = serialize_model(result.report.model, gofs, h.levels, rate_fits);
  MESHSEQ_RETURN_IF_ERROR(file.finish(model ? &*model : nullptr));
  if (model) {
    bits.model = 8 * (model->size() + kChunkOverhead);
    if (model->size() + kChunkOverhead != model_bytes) {
      return Internal("model chunk of {} bytes, {} planned", model->size() + kChunkOverhead, model_bytes);
    }
  }
  if (reconstruction) MESHSEQ_RETURN_IF_ERROR(reconstruction->finish());

  result.header = public_header(h);
  result.bytes = file.bytes();
  result.bpvf = 8.0 * static_cast<double>(result.bytes) / (static_cast<double>(h.vertex_count) * h.frame_count);
  bits.header = 8 * result.bytes - bits.total();
  result.report.model_rate_fits = rate_fits && !result.report.model.empty();
  const ErrorMetrics e = error.result();
  result.error = {e.kg_error_percent, e.rmse, e.max_abs_error, e.psnr_db};
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace

StatusOr<EncodeResult> encode_stream(FrameSource& source, ByteSink& out, const EncoderOptions& options,
                                     FrameSink* reconstruction) {
  return no_throw("encode", [&] { return encode_unguarded(source, out, options, reconstruction); });
}

StatusOr<EncodeResult> encode_memory(FrameSource& source, std::vector<uint8_t>* bytes, const EncoderOptions& options,
                                     FrameSink* reconstruction) {
  bytes->clear();
  MemorySink sink(bytes);
  return encode_stream(source, sink, options, reconstruction);
}

}  // namespace meshseq::codec

// The public entry points (meshseq/meshseq.h).
namespace meshseq {
namespace {

// Frames in memory as a source (the public encode() from memory).
class SpanSource final : public FrameSource {
 public:
  SpanSource(const SequenceInfo& info, std::span<const float> positions, std::span<const Triangle> faces)
      : info_(info), positions_(positions), faces_{info.vertex_count, {faces.begin(), faces.end()}} {}
  const SequenceInfo& info() const override { return info_; }
  const Connectivity* connectivity() const override { return faces_.triangles.empty() ? nullptr : &faces_; }
  Status read_frame(uint32_t index, std::span<float> xyz) override {
    const size_t stride = info_.floats_per_frame();
    std::copy_n(positions_.begin() + static_cast<std::ptrdiff_t>(index * stride), stride, xyz.begin());
    return {};
  }

 private:
  SequenceInfo info_;
  std::span<const float> positions_;
  Connectivity faces_;
};

// The reconstruction into a vector.
class VectorSink final : public FrameSink {
 public:
  explicit VectorSink(std::vector<float>* frames) : frames_(frames) { frames_->clear(); }
  Status write_frame(std::span<const float> xyz) override {
    frames_->insert(frames_->end(), xyz.begin(), xyz.end());
    return {};
  }
  Status finish() override { return {}; }

 private:
  std::vector<float>* frames_;
};

codec::EncoderOptions internal(const EncodeOptions& options) {
  codec::EncoderOptions o;
  static_cast<EncodeOptions&>(o) = options;
  return o;
}

class FileSink final : public codec::ByteSink {
 public:
  explicit FileSink(AtomicOutput& out) : out_(out) {}
  Status write(std::span<const uint8_t> bytes) override { return out_.write(bytes); }

 private:
  AtomicOutput& out_;
};

Status check_positions(const SequenceInfo& info, std::span<const float> positions) {
  if (positions.size() != info.floats_per_frame() * info.frame_count) {
    return InvalidArgument("encode: {} floats for {} frames x {} vertices x 3", positions.size(), info.frame_count,
                           info.vertex_count);
  }
  return {};
}

}  // namespace

Status validate(const EncodeOptions& o) {
  if (o.levels > codec::kMaxLevels) return InvalidArgument("--levels {} is out of range (0..10)", o.levels);
  if (o.clusters && (*o.clusters < 1 || *o.clusters > codec::kMaxClusters)) {
    return InvalidArgument("--clusters {} is out of range (1..64)", *o.clusters);
  }
  if (o.gof != 0 && o.gof % (1u << o.levels) != 0) {
    return InvalidArgument("--gof {} must be a multiple of 2^levels = {} (or 0 for the whole sequence)", o.gof,
                           1u << o.levels);
  }
  if (!(o.quality > -30 && o.quality < 40)) return InvalidArgument("--quality {} is out of range", o.quality);
  if (o.target_bpvf && o.target_kg) return InvalidArgument("--bpvf and --kg cannot be combined");
  if (o.target_bpvf && !(*o.target_bpvf > 0 && *o.target_bpvf < 1000)) {
    return InvalidArgument("--bpvf {} is out of range", *o.target_bpvf);
  }
  if (o.target_kg && !(*o.target_kg > 0 && *o.target_kg < 100)) {
    return InvalidArgument("--kg {} is out of range", *o.target_kg);
  }
  if (o.keep_model && !o.target_bpvf && !o.target_kg) {
    return InvalidArgument("--keep-model needs --bpvf or --kg (with --quality no model is used)");
  }
  return {};
}

StatusOr<EncodeResult> encode(FrameSource& source, const EncodeOptions& options, std::vector<uint8_t>* out,
                              FrameSink* reconstruction) {
  return codec::encode_memory(source, out, internal(options), reconstruction);
}

StatusOr<EncodeResult> encode_file(FrameSource& source, const EncodeOptions& options, const std::string& path,
                                   bool overwrite, FrameSink* reconstruction) {
  MESHSEQ_ASSIGN_OR_RETURN(AtomicOutput file, AtomicOutput::create(path, overwrite));
  FileSink sink(file);
  MESHSEQ_ASSIGN_OR_RETURN(EncodeResult r, codec::encode_stream(source, sink, internal(options), reconstruction));
  MESHSEQ_RETURN_IF_ERROR(file.commit());
  return r;
}

StatusOr<EncodeResult> encode(const SequenceInfo& info, std::span<const float> positions,
                              std::span<const Triangle> faces, const EncodeOptions& options, std::vector<uint8_t>* out,
                              std::vector<float>* reconstruction) {
  MESHSEQ_RETURN_IF_ERROR(check_positions(info, positions));
  return no_throw("encode", [&]() -> StatusOr<EncodeResult> {
    SpanSource source(info, positions, faces);
    std::optional<VectorSink> sink;
    if (reconstruction) sink.emplace(reconstruction);
    return encode(source, options, out, sink ? &*sink : nullptr);
  });
}

StatusOr<EncodeResult> encode_file(const SequenceInfo& info, std::span<const float> positions,
                                   std::span<const Triangle> faces, const EncodeOptions& options,
                                   const std::string& path, bool overwrite, std::vector<float>* reconstruction) {
  MESHSEQ_RETURN_IF_ERROR(check_positions(info, positions));
  return no_throw("encode", [&]() -> StatusOr<EncodeResult> {
    SpanSource source(info, positions, faces);
    std::optional<VectorSink> sink;
    if (reconstruction) sink.emplace(reconstruction);
    return encode_file(source, options, path, overwrite, sink ? &*sink : nullptr);
  });
}

}  // namespace meshseq
