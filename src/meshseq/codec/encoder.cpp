#include "meshseq/codec/encoder.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "meshseq/codec/encoder_input.h"
#include "meshseq/codec/format/model_chunk.h"
#include "meshseq/codec/gof_encoder.h"
#include "meshseq/codec/klt_encoder.h"
#include "meshseq/codec/rate/rate_controller.h"
#include "meshseq/core/file.h"
#include "meshseq/metrics/metrics.h"

namespace meshseq::codec {
namespace {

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

TemporalTransform transform_of(const EncodeOptions& o) {
  return o.transform.value_or(o.profile == Profile::kPaper ? TemporalTransform::kLifting : TemporalTransform::kKlt);
}

// Frames per window: the sequence in windows of nearly equal length, at most
// kMaxWindow frames (the longest window won on every sequence measured:
// docs/DECISIONS.md), or as asked.
uint32_t window_frames(uint32_t frames, uint32_t asked) {
  if (asked != 0) return std::min(asked, frames);
  const uint32_t windows = (frames + kMaxWindow - 1) / kMaxWindow;
  return (frames + windows - 1) / windows;
}

FileHeader make_header(const SequenceInfo& info, const EncoderOptions& options) {
  FileHeader h;
  h.frame_count = info.frame_count;
  h.vertex_count = info.vertex_count;
  h.frame_rate = info.frame_rate;
  h.start_time = info.start_time;
  if (transform_of(options) == TemporalTransform::kKlt) {
    h.gof_size = window_frames(info.frame_count, options.window);
    h.levels = 0;
    h.clusters = 1;
    h.profile = Profile::kDefault;
    h.compensation = false;
    h.cubic = false;
    h.transform = Transform::kKlt;
    return h;
  }
  h.gof_size = options.gof == 0 ? info.frame_count : std::min(options.gof, info.frame_count);
  h.levels = static_cast<uint8_t>(options.levels);
  h.clusters = static_cast<uint8_t>(options.clusters.value_or(options.profile == Profile::kPaper ? 4 : 1));
  h.profile = options.profile;
  h.compensation = options.compensation;
  h.lookahead_reference = static_cast<uint8_t>(options.lookahead.value_or(LookaheadReference::kLastFrame));
  h.cubic = options.cubic.value_or(options.profile != Profile::kPaper);
  return h;
}

// The trajectory KLT's search for the step that meets a target: the misses
// it stops at (relative), its trials at most, the range of Q = -log2(step /
// diagonal) it searches, and d ln(bpvf) / dQ for a first step.
constexpr double kKltKgTolerance = 0.02;
constexpr double kKltBpvfTolerance = 0.012;
constexpr int kKltMaxTrials = 10;
constexpr double kKltMinQuality = -20.0, kKltMaxQuality = 30.0;
constexpr double kKltBitsPerQuality = 0.31;
// The error of a kept component, in units of (V + 3n) q^2 / 12
// (modelled_window_quality()).
constexpr double kKltModelNoise = 1.09;
// With more than one window, each keeps between trials the vectors it needs
// at a step this much finer than the first trial's (or than the one that
// needed more): a search that goes finer analyses a window again.
constexpr double kKltKeepFactor = 4.0;
// The frames that the error and the reconstruction take at a time, by size.
constexpr size_t kKltFrameBytes = size_t{1} << 20;

// One encode: the file's head (header, connectivity), the plan of the rate
// control (its first pass), the GOFs in order, the tail.
class SequenceEncoder {
 public:
  SequenceEncoder(FrameSource& source, ByteSink& out, const EncoderOptions& options, FrameSink* reconstruction)
      : options_(options), source_(source), file_(out), reconstruction_(reconstruction) {}

  StatusOr<EncodeResult> run();

 private:
  Status start();
  Status plan();
  Status code_gofs();
  Status add(uint32_t g, const GofLayout& layout, CodedGof coded, Carry& carry);
  Status finish();

  // The trajectory KLT: every window analysed once, then coded at one step
  // for the whole sequence (searched for with a target). With `write` the
  // windows go into the file as they are coded; a trial of the search keeps
  // them instead, and the one chosen goes into the file as it is (with a
  // reconstruction to write, its step is coded once more).
  struct WindowTrial {
    float step = 0.0f;
    uint64_t bytes = 0;  // of the whole file
    ErrorMetrics error;
    std::optional<ErrorAccumulator> accumulator;
    std::vector<GofReport> gofs;
    std::vector<std::vector<uint8_t>> chunks;  // without `write`, until dropped
  };
  Status code_windows();
  Status read_window(uint32_t w);
  StatusOr<WindowTrial> code_all_windows(float step, bool write);
  Status add_window(const GofReport& gof, std::span<const uint8_t> chunk);
  Status commit_windows(WindowTrial trial);
  StatusOr<WindowTrial> search_window_step();
  double first_window_quality() const;
  double modelled_window_quality() const;
  double min_window_quality() const;
  double max_window_quality() const;

  const EncoderOptions& options_;
  RangeCheckedSource source_;
  ContainerWriter file_;
  FrameSink* reconstruction_;
  FileHeader h_;
  connectivity::Encoded connectivity_;
  connectivity::Decoded decoded_;  // the connectivity as the decoder will have it
  std::unique_ptr<FrameSource> reordered_;
  FrameSource* frames_ = nullptr;  // the source, in the coder's vertex order
  std::optional<GofEncoder> gof_encoder_;
  std::optional<RateController> rate_;  // with a target (target_bpvf or target_kg)
  uint64_t model_bytes_ = 0;            // of the 'M' chunk, known in advance
  HugeVector<float> frames_buffer_, originals_;
  std::optional<ErrorAccumulator> error_;
  EncodeResult result_;
  uint32_t uniform_gofs_ = 0;  // GOFs coded with --quality's one step
  // The trajectory KLT.
  CodingGraph graph_;
  std::vector<WindowAnalysis> analyses_;
  Trajectories window_;
  KltScratch scratch_;
  int64_t window_read_ = -1;                          // the window in window_
  std::vector<float> originals_chunk_, recon_chunk_;  // a few frames each
  double min_step_ = 0.0;                             // the finest step the format holds for this sequence
  double spread_sq_ = 0.0;                            // ||G - E(G)||^2, the KG error's denominator
  double residual_sq_ = 0.0;                          // the windows' energy beyond their components'

  uint32_t window_trials_ = 0;
};

StatusOr<EncodeResult> SequenceEncoder::run() {
  const auto begin = std::chrono::steady_clock::now();
  MESHSEQ_RETURN_IF_ERROR(validate(options_));
  MESHSEQ_RETURN_IF_ERROR(start());
  if (h_.transform == Transform::kKlt) {
    MESHSEQ_RETURN_IF_ERROR(code_windows());
  } else {
    if (rate_ && rate_->two_pass()) MESHSEQ_RETURN_IF_ERROR(plan());
    MESHSEQ_RETURN_IF_ERROR(code_gofs());
  }
  MESHSEQ_RETURN_IF_ERROR(finish());
  result_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return std::move(result_);
}

Status SequenceEncoder::start() {
  const SequenceInfo& info = source_.info();
  if (info.frame_count == 0 || info.vertex_count == 0) {
    return InvalidArgument("nothing to encode: {} frames x {} vertices", info.frame_count, info.vertex_count);
  }
  h_ = make_header(info, options_);
  {
    std::vector<float> first(info.floats_per_frame());
    MESHSEQ_RETURN_IF_ERROR(source_.read_frame(0, first));
    h_.bbox_diagonal = bbox_diagonal(first);
  }
  Connectivity no_faces{info.vertex_count, {}};
  const Connectivity& conn = source_.connectivity() ? *source_.connectivity() : no_faces;
  h_.face_count = static_cast<uint32_t>(conn.triangles.size());
  connectivity::EncodeOptions conn_options;
  conn_options.method = options_.connectivity_method;
  conn_options.keep_vertex_order = options_.keep_vertex_order;
  MESHSEQ_ASSIGN_OR_RETURN(connectivity_, connectivity::encode(conn, conn_options));
  // Without the permutation the decoder's vertices come in the coder's
  // order: every frame is coded in that order too.
  if (!connectivity_.decoded_to_input.empty()) {
    reordered_ = make_permuted_source(source_, connectivity_.decoded_to_input);
  }
  frames_ = reordered_ ? reordered_.get() : &source_;
  // The coding graph must be the decoder's: built from the connectivity as
  // decoded (its face order is the coder's, not the input's).
  auto decoded = connectivity::decode(connectivity_.bytes, info.vertex_count);
  if (!decoded.ok()) return Internal("connectivity does not decode: {}", decoded.status().message());
  decoded_ = std::move(*decoded);
  // The geometry in the Touma-Gotsman traversal's order (docs/DECISIONS.md
  // "Coding order"), except in the paper profile, which keeps the paper's
  // index order unless asked.
  h_.traversal_order = options_.traversal_order.value_or(options_.profile != Profile::kPaper) &&
                       decoded_.traversal_order.size() == info.vertex_count;
  MESHSEQ_RETURN_IF_ERROR(file_.begin(h_, connectivity_.bytes));
  PartBits& bits = result_.report.parts;
  bits.connectivity = 8 * connectivity_.symbol_bytes;
  bits.permutation = 8 * connectivity_.permutation_bytes;
  bits.hf.assign(h_.levels, 0);

  error_.emplace(h_.vertex_count);
  if (h_.transform == Transform::kKlt) {
    graph_ = coding_graph_for(h_, decoded_.connectivity, decoded_.traversal_order);
    return {};
  }
  gof_encoder_.emplace(h_, decoded_.connectivity, decoded_.traversal_order, options_.quality, options_.threads);
  if (options_.target_bpvf || options_.target_kg) {
    // The default profile plans the whole sequence first; a single GOF
    // needs no plan.
    const bool paper = h_.profile == Profile::kPaper;
    const bool sequence = options_.rate_plan == RatePlan::kAuto ? !paper : options_.rate_plan == RatePlan::kSequence;
    rate_.emplace(h_, options_.target_bpvf, options_.target_kg, sequence && h_.gof_count() > 1);
    // The 'M' chunk's size is known in advance: part of the --bpvf budget.
    if (options_.keep_model) model_bytes_ = model_chunk_bytes(h_.gof_count(), h_.levels, !paper);
    rate_->start(file_.bytes(), model_bytes_);
  }
  return {};
}

Status SequenceEncoder::plan() {
  GofReader reader(*frames_, h_);
  Carry carry;
  for (uint32_t g = 0; g < h_.gof_count(); ++g) {
    const GofLayout layout = gof_layout_for(h_, g);
    MESHSEQ_RETURN_IF_ERROR(reader.read(g, layout, carry, frames_buffer_, originals_));
    // No reconstruction in this pass: frame 0 is taken as read.
    carry.reconstructed.assign(originals_.begin(),
                               originals_.begin() + static_cast<std::ptrdiff_t>(size_t{h_.vertex_count} * 3));
    const GofPayload payload = gof_encoder_->prepare(g, layout, frames_buffer_, carry);
    const AllocationProblem problem = gof_encoder_->problem(payload, layout, carry);
    rate_->plan_gof(
        problem, gof_encoder_->side_bits(payload, layout), reader.spread(originals_),
        [&](const GofSteps& steps) { return gof_encoder_->code(payload, steps, layout, carry, originals_); });
  }
  rate_->plan();
  return {};
}

Status SequenceEncoder::code_gofs() {
  GofReader reader(*frames_, h_);
  Carry carry;
  for (uint32_t g = 0; g < h_.gof_count(); ++g) {
    const GofLayout layout = gof_layout_for(h_, g);
    MESHSEQ_RETURN_IF_ERROR(reader.read(g, layout, carry, frames_buffer_, originals_));
    const double spread = reader.spread(originals_);
    const GofPayload payload = gof_encoder_->prepare(g, layout, frames_buffer_, carry);
    const auto code = [&](const GofSteps& steps) {
      return gof_encoder_->code(payload, steps, layout, carry, originals_);
    };
    CodedGof coded;
    if (!rate_) {
      coded = code(gof_encoder_->uniform_steps());
      ++uniform_gofs_;
    } else {
      const AllocationProblem problem = gof_encoder_->problem(payload, layout, carry);
      RateController::Attempt kept =
          rate_->code_to_target(g, problem, gof_encoder_->side_bits(payload, layout), spread, code);
      for (const SubbandReport& s : subband_reports(g, kept.problem, kept.coded.payload.steps, kept.allocation)) {
        result_.report.model.push_back(s);
      }
      coded = std::move(kept.coded);
      rate_->commit(coded.bits(), spread, coded.error);
    }
    MESHSEQ_RETURN_IF_ERROR(add(g, layout, std::move(coded), carry));
  }
  return {};
}

// Writes GOF g's chunk, counts its bits and error, and hands its frames to
// the reconstruction and its decoded look-ahead to the next GOF.
Status SequenceEncoder::add(uint32_t g, const GofLayout& layout, CodedGof coded, Carry& carry) {
  MESHSEQ_RETURN_IF_ERROR(file_.add_gof(coded.chunk));
  const GofPayload& payload = coded.payload;
  GofReport gof;
  gof.first_frame = payload.first_frame;
  gof.frames = payload.frames;
  gof.bytes = coded.chunk.size();
  gof.steps = payload.steps;
  gof.compensation_bytes = payload.label_bytes + payload.displacement_bytes;
  gof.lf_bytes = payload.lf_bytes;
  gof.hf_bytes.assign(payload.hf_bytes.begin(), payload.hf_bytes.end());
  PartBits& bits = result_.report.parts;
  bits.compensation += 8 * gof.compensation_bytes;
  bits.lf += 8 * gof.lf_bytes;
  for (size_t j = 0; j < gof.hf_bytes.size(); ++j) bits.hf[j] += 8 * gof.hf_bytes[j];
  result_.report.gofs.push_back(std::move(gof));

  const size_t stride = size_t{h_.vertex_count} * 3;
  for (uint32_t t = 0; t < layout.frames; ++t) {
    std::span<const float> rec(coded.recon.data() + size_t{t} * stride, stride);
    error_->add_frame(std::span<const float>(originals_).subspan(size_t{t} * stride, stride), rec);
    if (reconstruction_) MESHSEQ_RETURN_IF_ERROR(reconstruction_->write_frame(rec));
  }
  if (layout.has_lookahead) {
    carry.reconstructed.assign(coded.recon.begin() + static_cast<std::ptrdiff_t>(size_t{layout.frames} * stride),
                               coded.recon.end());
  }
  if (options_.progress) options_.progress(g * h_.gof_size + layout.frames, h_.frame_count);
  return {};
}

Status SequenceEncoder::read_window(uint32_t w) {
  if (window_read_ == int64_t{w}) return {};
  const size_t stride = size_t{h_.vertex_count} * 3;
  const uint32_t n = h_.gof_frames(w);
  window_read_ = -1;
  window_.resize(n, h_.vertex_count);
  const uint32_t step = static_cast<uint32_t>(originals_chunk_.size() / stride);
  for (uint32_t t0 = 0; t0 < n; t0 += step) {
    const uint32_t count = std::min(step, n - t0);
    for (uint32_t t = 0; t < count; ++t) {
      MESHSEQ_RETURN_IF_ERROR(frames_->read_frame(w * h_.gof_size + t0 + t,
                                                  std::span<float>(originals_chunk_).subspan(t * stride, stride)));
    }
    window_.set_frames(t0, count, originals_chunk_);
  }
  window_read_ = w;
  return {};
}

Status SequenceEncoder::code_windows() {
  const size_t stride = size_t{h_.vertex_count} * 3;
  const size_t chunk_frames = std::clamp<size_t>(kKltFrameBytes / (sizeof(float) * stride), 1, h_.gof_size);
  originals_chunk_.resize(chunk_frames * stride);
  recon_chunk_.resize(chunk_frames * stride);
  // The vectors each window keeps: with one window none at first, but its
  // reduction, from which the trials find those they need (the search may
  // go anywhere); with more, those of the candidates at the first trial's
  // step (no coarser than it will be: the finest step the format holds is
  // not known yet), a margin finer with a search.
  const bool search = options_.target_bpvf || options_.target_kg;
  const float diagonal = std::max(h_.bbox_diagonal, 1e-30f);
  double keep_step = 0.0;
  if (h_.gof_count() > 1) {
    keep_step = search ? diagonal * std::exp2(-first_window_quality()) / kKltKeepFactor
                       : diagonal * static_cast<float>(std::exp2(-options_.quality));
  }
  double max_abs = 0.0;
  for (uint32_t w = 0; w < h_.gof_count(); ++w) {
    MESHSEQ_RETURN_IF_ERROR(read_window(w));
    // In one pass over the window: its largest value, the KG error's
    // spread row by row (a frame's axis: its values' squares less V times
    // their mean's), and its total energy.
    double energy = 0.0;
    {
      const size_t rows = 3 * size_t{window_.n};
      std::vector<double> sum(rows, 0.0), squares(rows, 0.0);
      for (size_t v = 0; v < window_.vertices; ++v) {
        const double* y = window_.values.data() + v * rows;
        for (size_t r = 0; r < rows; ++r) {
          sum[r] += y[r], squares[r] += y[r] * y[r];
          max_abs = std::max(max_abs, std::abs(y[r]));
        }
      }
      for (size_t r = 0; r < rows; ++r) {
        spread_sq_ += squares[r] - sum[r] * sum[r] / window_.vertices;
        energy += squares[r];
      }
    }
    analyses_.push_back(analyse_window(window_, keep_step, options_.threads));
    for (double e : analyses_.back().energy) energy -= e;
    residual_sq_ += std::max(0.0, energy);
  }
  // The finest step whose values stay within the format's ranges: the
  // coefficients (at most sqrt(3n) max |x|) within 2^25 steps (the basis's
  // steps are bounded on their own: klt_encoder.cpp).
  min_step_ = std::max(max_abs * std::sqrt(3.0 * h_.gof_size) * 0x1p-25, 1e-30);
  float step = diagonal * static_cast<float>(std::exp2(-options_.quality));
  step = std::max(step, static_cast<float>(min_step_));
  // The coefficient matrix for the most candidates of a window at the
  // first step coded, before the first trial.
  const float first_step =
      search ? static_cast<float>(double{diagonal} * std::exp2(-std::clamp(first_window_quality(), min_window_quality(),
                                                                           max_window_quality())))
             : step;
  uint32_t most = 0;
  for (const WindowAnalysis& a : analyses_) most = std::max(most, candidate_count(a, first_step));
  scratch_.reserve(most, h_.vertex_count);
  if (search) {
    MESHSEQ_ASSIGN_OR_RETURN(WindowTrial best, search_window_step());
    if (!reconstruction_) return commit_windows(std::move(best));
    step = best.step;
  }
  return code_all_windows(step, true).status();
}

StatusOr<SequenceEncoder::WindowTrial> SequenceEncoder::code_all_windows(float step, bool write) {
  const size_t stride = size_t{h_.vertex_count} * 3;
  const uint32_t chunk_frames = static_cast<uint32_t>(originals_chunk_.size() / stride);
  ErrorAccumulator error(h_.vertex_count);
  std::vector<uint64_t> offsets;
  uint64_t bytes = file_.bytes();
  WindowTrial trial;
  trial.step = step;
  for (uint32_t w = 0; w < h_.gof_count(); ++w) {
    MESHSEQ_RETURN_IF_ERROR(read_window(w));
    const uint32_t n = h_.gof_frames(w);
    WindowAnalysis& analysis = analyses_[w];
    if (!find_vectors(analysis, candidate_count(analysis, step))) {
      analysis = WindowAnalysis{};
      analysis = analyse_window(window_, step / kKltKeepFactor, options_.threads);
    }
    CodedWindow coded = code_window(analysis, window_, w, w * h_.gof_size, step, graph_, scratch_, options_.threads);
    offsets.push_back(bytes);
    bytes += coded.chunk.size();
    for (uint32_t t0 = 0; t0 < n; t0 += chunk_frames) {
      const uint32_t count = std::min(chunk_frames, n - t0);
      window_.get_frames(t0, count, originals_chunk_);
      reconstruct_frames(coded, n, h_.vertex_count, t0, count, recon_chunk_.data(), options_.threads);
      for (uint32_t t = 0; t < count; ++t) {
        const std::span<const float> rec(recon_chunk_.data() + t * stride, stride);
        error.add_frame(std::span<const float>(originals_chunk_).subspan(t * stride, stride), rec);
        if (write && reconstruction_) MESHSEQ_RETURN_IF_ERROR(reconstruction_->write_frame(rec));
      }
    }
    GofReport gof;
    gof.first_frame = w * h_.gof_size;
    gof.frames = n;
    gof.bytes = coded.chunk.size();
    gof.steps.lf = {step, step, step};
    gof.components = coded.components;
    gof.basis_bytes = coded.basis_bytes;
    gof.coefficient_bytes = coded.coefficient_bytes;
    if (write) {
      MESHSEQ_RETURN_IF_ERROR(add_window(gof, coded.chunk));
    } else {
      trial.gofs.push_back(std::move(gof));
      trial.chunks.push_back(std::move(coded.chunk));
    }
  }
  if (write) error_ = error;
  trial.bytes = bytes + kChunkOverhead + serialize_index(offsets).size() + kTrailerBytes;
  trial.error = error.result();
  trial.accumulator = error;
  return trial;
}

// Writes a window's chunk and counts its bits.
Status SequenceEncoder::add_window(const GofReport& gof, std::span<const uint8_t> chunk) {
  MESHSEQ_RETURN_IF_ERROR(file_.add_gof(chunk));
  PartBits& bits = result_.report.parts;
  bits.basis += 8 * gof.basis_bytes;
  bits.coefficients += 8 * gof.coefficient_bytes;
  result_.report.gofs.push_back(gof);
  if (options_.progress) options_.progress(gof.first_frame + gof.frames, h_.frame_count);
  return {};
}

// The windows of a trial into the file, as code_all_windows(step, true)
// would have written them.
Status SequenceEncoder::commit_windows(WindowTrial trial) {
  for (size_t w = 0; w < trial.gofs.size(); ++w) MESHSEQ_RETURN_IF_ERROR(add_window(trial.gofs[w], trial.chunks[w]));
  error_ = *trial.accumulator;
  return {};
}

// The search's first guess from the sequences measured (docs/DECISIONS.md):
// KG 0.15 % and about 1.6 bpvf near Q = 9.4; within the search's range.
// With --kg, after the analyses: the quality at which a model of the error
// meets the target. A component of energy e costs min(e, (V + 3n) q^2 / 12)
// at step q (dropped, or its V coefficients and 3n basis entries quantized
// with steps of q and about q / sqrt(e)), the energy beyond the components
// is lost. Bisection on Q (the error falls as Q grows).
double SequenceEncoder::modelled_window_quality() const {
  const double target = *options_.target_kg / 100.0;
  const double diagonal = std::max(h_.bbox_diagonal, 1e-30f);
  auto error = [&](double quality) {
    const double q = diagonal * std::exp2(-quality);
    double d = residual_sq_;
    for (const WindowAnalysis& a : analyses_) {
      const double kept = kKltModelNoise * (static_cast<double>(a.vertices) + 3.0 * a.n) * q * q / 12.0;
      for (double e : a.energy) d += std::min(e, kept);
    }
    return spread_sq_ > 0.0 ? std::sqrt(d / spread_sq_) : 0.0;
  };
  double lo = min_window_quality(), hi = max_window_quality();
  if (!(spread_sq_ > 0.0) || !(hi > lo)) return first_window_quality();
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (error(mid) > target ? lo : hi) = mid;
  }
  return hi;
}

double SequenceEncoder::first_window_quality() const {
  const bool kg = options_.target_kg.has_value();
  const double target = kg ? *options_.target_kg : *options_.target_bpvf;
  const double quality = kg ? 9.4 - std::log2(target / 0.15) : 9.4 + std::log(target / 1.6) / kKltBitsPerQuality;
  return std::clamp(quality, kKltMinQuality, kKltMaxQuality);
}

// The finest the search tries: Q at most kKltMaxQuality, the step no finer
// than the format holds.
double SequenceEncoder::max_window_quality() const {
  return std::min(kKltMaxQuality, std::log2(std::max(h_.bbox_diagonal, 1e-30f) / min_step_));
}

// The coarsest: kKltMinQuality, or the finest where the format holds no
// finer step than that (points far from the origin with a tiny extent: the
// bounding box's diagonal is then below the finest step the format holds).
double SequenceEncoder::min_window_quality() const { return std::min(kKltMinQuality, max_window_quality()); }

// The trial that meets --kg or --bpvf over the sequence: error and bits are
// monotone in the step, smooth in its logarithm; secant steps on
// Q = -log2(step / diagonal) against the logarithm of the miss, inside the
// bracket once two trials straddle the target.
StatusOr<SequenceEncoder::WindowTrial> SequenceEncoder::search_window_step() {
  const bool kg = options_.target_kg.has_value();
  const double target = kg ? *options_.target_kg : *options_.target_bpvf;
  const double tolerance = kg ? kKltKgTolerance : kKltBpvfTolerance;
  const double diagonal = std::max(h_.bbox_diagonal, 1e-30f);
  const double vertex_frames = static_cast<double>(h_.vertex_count) * h_.frame_count;
  const double max_quality = max_window_quality(), min_quality = min_window_quality();
  // g(Q): the log of the miss, increasing in Q (finer steps: less error, more bits).
  struct Point {
    double q, g;
  };
  std::vector<Point> points;
  std::vector<WindowTrial> trials;
  // The trials that can still be chosen below: the first nearest the target
  // and, for bits, the first nearest under it; the others' windows are
  // dropped.
  size_t nearest = 0;
  std::optional<size_t> under;
  auto trial = [&](double quality) -> Status {
    MESHSEQ_ASSIGN_OR_RETURN(WindowTrial t,
                             code_all_windows(static_cast<float>(diagonal * std::exp2(-quality)), false));
    ++window_trials_;
    const double value = kg ? t.error.kg_error_percent : 8.0 * static_cast<double>(t.bytes) / vertex_frames;
    const double miss = std::log(std::max(value, 1e-12) / target);
    points.push_back({quality, kg ? -miss : miss});
    trials.push_back(std::move(t));
    const size_t i = points.size() - 1;
    if (std::abs(points[i].g) < std::abs(points[nearest].g)) nearest = i;
    if (!kg && points[i].g <= 0 && (!under || points[i].g > points[*under].g)) under = i;
    for (size_t j = 0; j < i + 1; ++j) {
      if (j != nearest && j != under) trials[j].chunks = {};
    }
    return {};
  };
  double quality = kg ? modelled_window_quality() : first_window_quality();
  for (int i = 0; i < kKltMaxTrials; ++i) {
    MESHSEQ_RETURN_IF_ERROR(trial(std::clamp(quality, min_quality, max_quality)));
    if (std::abs(points.back().g) <= std::log1p(tolerance)) break;
    const Point* below = nullptr;
    const Point* above = nullptr;
    for (const Point& p : points) {
      if (p.g < 0 && (!below || p.q > below->q)) below = &p;
      if (p.g > 0 && (!above || p.q < above->q)) above = &p;
    }
    if (below && above) {
      const double t = std::clamp(-below->g / (above->g - below->g), 0.05, 0.95);
      quality = below->q + t * (above->q - below->q);
    } else {
      const Point& last = points.back();
      double slope = kg ? std::log(2.0) : kKltBitsPerQuality;
      if (points.size() >= 2) {
        const Point& prev = points[points.size() - 2];
        if (std::abs(last.q - prev.q) > 1e-9 && (last.g - prev.g) / (last.q - prev.q) > 0.05) {
          slope = (last.g - prev.g) / (last.q - prev.q);
        }
      }
      quality = last.q - std::clamp(last.g / slope, -6.0, 6.0);
      if (quality <= min_quality && last.q <= min_quality) break;
      if (quality >= max_quality && last.q >= max_quality) break;
    }
  }
  // The trial nearest the target (bits: the nearest at or under it, if any).
  size_t best = nearest;
  if (!kg && points[best].g > std::log1p(tolerance) && under) best = *under;
  return std::move(trials[best]);
}

Status SequenceEncoder::finish() {
  const bool rate_fits = h_.profile != Profile::kPaper;
  PartBits& bits = result_.report.parts;
  std::optional<std::vector<uint8_t>> model;
  if (options_.keep_model) model = serialize_model(result_.report.model, h_.gof_count(), h_.levels, rate_fits);
  MESHSEQ_RETURN_IF_ERROR(file_.finish(model ? &*model : nullptr));
  if (model) {
    bits.model = 8 * (model->size() + kChunkOverhead);
    if (model->size() + kChunkOverhead != model_bytes_) {
      return Internal("model chunk of {} bytes, {} planned", model->size() + kChunkOverhead, model_bytes_);
    }
  }
  if (reconstruction_) MESHSEQ_RETURN_IF_ERROR(reconstruction_->finish());
  result_.header = public_header(h_);
  result_.bytes = file_.bytes();
  result_.bpvf = 8.0 * static_cast<double>(result_.bytes) / (static_cast<double>(h_.vertex_count) * h_.frame_count);
  bits.header = 8 * result_.bytes - bits.total();
  result_.report.model_rate_fits = rate_fits && !result_.report.model.empty();
  const ErrorMetrics e = error_->result();
  result_.error = {e.kg_error_percent, e.rmse, e.max_abs_error, e.psnr_db};
  result_.attempts = uniform_gofs_ + (rate_ ? rate_->attempts() : 0) + window_trials_;
  return {};
}

}  // namespace

StatusOr<EncodeResult> encode_stream(FrameSource& source, ByteSink& out, const EncoderOptions& options,
                                     FrameSink* reconstruction) {
  return no_throw("encode", [&] { return SequenceEncoder(source, out, options, reconstruction).run(); });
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
  const bool klt = codec::transform_of(o) == TemporalTransform::kKlt;
  if (klt && o.profile == Profile::kPaper) {
    return InvalidArgument("--transform klt is not the paper's: --profile paper has the lifting only");
  }
  if (o.window > codec::kMaxWindow) {
    return InvalidArgument("--window {} is out of range (0..{})", o.window, codec::kMaxWindow);
  }
  if (klt && o.keep_model) {
    return InvalidArgument("--keep-model keeps the lifting's bit allocation model: it needs --transform lifting");
  }
  if (!klt && o.gof != 0 && o.gof % (1u << o.levels) != 0) {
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
