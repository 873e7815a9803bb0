#include "meshseq/codec/decoder.h"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <thread>

#include "meshseq/codec/format/model_chunk.h"
#include "meshseq/codec/quantization.h"
#include "meshseq/codec/reconstruction.h"
#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/core/file.h"

namespace meshseq {

using namespace codec;

// A GOF of the pipeline. Set at creation (then read-only): g, status (of
// reading and parsing the chunk), bytes, decoding's parse, labels. Guarded by
// pipeline_mutex_: remaining, next, lf_done, lf_failed, first_frame(_known),
// out_of_memory, reconstructing, reconstructed, taken; a stream's job alone
// writes its frames, the reconstruction job alone `frames` (until taken).
struct Decoder::Impl::Pending {
  uint32_t g = 0;
  Status status;
  std::vector<uint8_t> bytes;
  std::unique_ptr<GofDecoding> decoding;
  std::vector<uint8_t> labels;     // in force for g (after its chunk)
  std::vector<float> first_frame;  // frame 0 of g (empty for GOF 0)
  bool first_frame_known = false;
  uint32_t remaining = 0;  // stream jobs not finished
  bool lf_done = false, lf_failed = false;
  bool broken = false;  // the previous GOF's LF failed: no frame 0
  bool out_of_memory = false;
  bool cancelled = false;
  // The reconstruction runs on the pool once the streams are decoded and
  // frame 0 is known (counted in `remaining` while queued); where it did not
  // run or failed, decode_gof() reconstructs on its own thread.
  bool reconstructing = false, reconstructed = false;
  bool taken = false;           // decode_gof() has it: nothing more starts
  HugeVector<float> frames;     // (frames + 1) x 3V, once reconstructed
  std::weak_ptr<Pending> next;  // g + 1, whose LF waits for this one's
};

namespace {
// A GOF decodes ahead only while its working memory stays below this (the
// pipeline holds two GOFs' quantized values).
[[maybe_unused]] constexpr uint64_t kPipelineGofBytes = uint64_t{256} << 20;

// Frame 0 of the next GOF as it decodes: the look-ahead LF values of `p`.
std::vector<float> lookahead_frame(const GofPayload& p, size_t stride, int shift) {
  std::vector<float> out(stride);
  dequantize_frame(p.q.data() + size_t{p.frames} * stride, stride, p.steps.lf, shift, out.data());
  return out;
}
}  // namespace

Decoder::Impl::~Impl() {
  cancel_pipeline();
  pool_.reset();
}

StatusOr<std::unique_ptr<Decoder::Impl>> Decoder::Impl::open(std::unique_ptr<ByteSource> source,
                                                             const DecodeOptions& limits) {
  const std::string name = source->name();
  return no_throw(name, [&] { return open_unguarded(std::move(source), limits); });
}

StatusOr<std::unique_ptr<Decoder::Impl>> Decoder::Impl::open_unguarded(std::unique_ptr<ByteSource> source,
                                                                       const DecodeOptions& limits) {
  std::unique_ptr<Impl> d(new Impl());
  d->limits_ = limits;
  const ByteSource& src = *source;
  const std::string& name = src.name();
  MESHSEQ_ASSIGN_OR_RETURN(FileHead head, read_head(src, limits));
  d->header_ = head.header;
  d->version_ = head.version;
  meshseq::connectivity::DecodeLimits climits;
  climits.max_vertices = limits.max_vertices;
  auto conn = meshseq::connectivity::decode(head.connectivity, d->header_.vertex_count, climits);
  if (!conn.ok()) {
    return std::move(conn).take_status().context(fmt::format("{}: offset {}", name, head.connectivity_offset));
  }
  d->connectivity_ = std::move(conn->connectivity);
  d->connectivity_bytes_ = head.connectivity.size();
  d->permutation_bytes_ = conn->permutation_bytes;
  if (d->connectivity_.triangles.size() != d->header_.face_count) {
    return Corrupt("{}: offset {}: connectivity has {} faces, the header says {}", name, head.connectivity_offset,
                   d->connectivity_.triangles.size(), d->header_.face_count);
  }
  MESHSEQ_ASSIGN_OR_RETURN(d->tail_, read_tail(src, head));
  d->public_header_ = public_header(d->header_, d->version_);
  d->info_.frame_count = d->header_.frame_count;
  d->info_.vertex_count = d->header_.vertex_count;
  d->info_.frame_rate = d->header_.frame_rate;
  d->info_.start_time = d->header_.start_time;
  d->graph_ = coding_graph_for(d->header_, d->connectivity_, conn->traversal_order);
  d->source_ = std::move(source);
  return d;
}

StatusOr<std::vector<uint8_t>> Decoder::Impl::read_gof_chunk(uint32_t g, std::vector<uint8_t> buffer) const {
  std::vector<uint8_t> payload = std::move(buffer);
  MESHSEQ_RETURN_IF_ERROR(codec::read_gof_chunk(*source_, tail_, g, &payload));
  return payload;
}

Status Decoder::Impl::prepare_labels(uint32_t g) {
  if (labels_for_ == int64_t{g}) return {};
  // Walk back to the chunk that sent the labels in force at g.
  int64_t from = g;
  for (; from >= 0; --from) {
    if (labels_for_ == from) break;  // known labels, reused up to g
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_gof_chunk(static_cast<uint32_t>(from)));
    auto p = decode_gof_payload(bytes, header_, static_cast<uint32_t>(from), {}, graph_, {}, DecodeDepth::kLabels,
                                limits_.threads);
    if (!p.ok()) return std::move(p).take_status().context(fmt::format("{}: GOF {}", source_->name(), from));
    if (p->cluster_mode == ClusterMode::kNew) {
      labels_ = std::move(p->labels);
      break;
    }
    if (p->cluster_mode == ClusterMode::kSingle) {
      labels_.clear();
      break;
    }
  }
  if (from < 0) return Corrupt("{}: GOF {} reuses cluster labels that no GOF sent", source_->name(), g);
  labels_for_ = g;
  return {};
}

Status Decoder::Impl::prepare_first_frame(uint32_t g) {
  if (g == 0 || first_frame_for_ == int64_t{g}) return {};
  // Frame 0 of GOF g is the look-ahead LF value of chunk g - 1. When LF
  // streams refer to their GOF's frame 0, that needs the chain of LF streams
  // from the last frame 0 known (or from the start).
  uint32_t from = g - 1;
  if (lf_refers_to_first_frame(header_)) {
    from = first_frame_for_ >= 1 && first_frame_for_ < int64_t{g} ? static_cast<uint32_t>(first_frame_for_) : 0;
  }
  const size_t stride = info_.floats_per_frame();
  for (uint32_t h = from; h < g; ++h) {
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_gof_chunk(h));
    const bool known = h > 0 && first_frame_for_ == int64_t{h};
    auto p = decode_gof_payload(bytes, header_, h, {}, graph_,
                                known ? std::span<const float>(first_frame_) : std::span<const float>(),
                                DecodeDepth::kLowFrequency, limits_.threads);
    if (!p.ok()) return std::move(p).take_status().context(fmt::format("{}: GOF {}", source_->name(), h));
    first_frame_ = lookahead_frame(*p, stride, value_shift(header_));
    first_frame_for_ = h + 1;
  }
  return {};
}

StatusOr<std::span<const float>> Decoder::Impl::decode_gof(uint32_t g) {
  auto frames = no_throw(source_->name(), [&] { return decode_gof_unguarded(g); });
  if (!frames.ok() && frames.status().code() == StatusCode::kOutOfMemory) {
    // Nothing decoded so far is trusted after an allocation failed midway.
    cancel_pipeline();
    current_ = labels_for_ = first_frame_for_ = -1;
  }
  return frames;
}

void Decoder::Impl::cancel_pipeline() {
  std::lock_guard lock(pipeline_mutex_);
  for (auto& p : pipeline_) p->cancelled = true;
  pipeline_.clear();
}

void Decoder::Impl::submit_stream(const std::shared_ptr<Pending>& p, uint32_t k) {
  pool_->submit([this, p, k] {
    bool ok = false, out_of_memory = false, ran = false;
    std::unique_ptr<SpatialScratch> scratch;
    {
      std::lock_guard lock(pipeline_mutex_);
      ran = !p->cancelled;
      if (!spare_scratch_.empty()) scratch = std::move(spare_scratch_.back()), spare_scratch_.pop_back();
    }
    if (ran) {
      try {
        if (!scratch) scratch = std::make_unique<SpatialScratch>();
        ok = p->decoding->decode(k, graph_, scratch.get());
      } catch (...) {
        // bad_alloc or length_error: no exception may leave a worker.
        out_of_memory = true;
      }
    }
    std::vector<float> lookahead;
    std::shared_ptr<Pending> next;
    if (k == 0) {
      // lf_done and the link to the next GOF are read and written in one
      // step, which start_pending() matches under the same lock: either it
      // sees the LF done and takes frame 0 itself, or it has linked `next`
      // before this reads it. (Marking the LF done only later lost the
      // hand-over when the next GOF linked itself in between: its frame 0
      // stayed unknown.)
      std::unique_lock lock(pipeline_mutex_);
      p->lf_done = ok;
      p->lf_failed = !ok;
      next = p->next.lock();
      lock.unlock();
      if (ok && next) {
        try {
          lookahead = lookahead_frame(p->decoding->payload, info_.floats_per_frame(), value_shift(header_));
        } catch (...) {
          ok = false, out_of_memory = true;
        }
      }
    }
    std::lock_guard lock(pipeline_mutex_);
    if (k == 0) {
      if (next && !next->cancelled && next->status.ok() && !next->first_frame_known) {
        if (ok) {
          next->first_frame = std::move(lookahead);
          next->first_frame_known = true;
          if (lf_refers_to_first_frame(header_)) {
            next->decoding->set_first_frame(next->first_frame);
            submit_stream(next, 0);
          } else {
            // Its streams may all be done already (paper profile).
            maybe_submit_reconstruction(next, 0);
          }
        } else if (lf_refers_to_first_frame(header_)) {
          // Its LF stream will never run.
          next->broken = true;
          --next->remaining;
        } else {
          next->broken = true;
        }
      }
    }
    if (out_of_memory) p->out_of_memory = true;
    if (scratch) {
      try {
        spare_scratch_.push_back(std::move(scratch));
      } catch (...) {
        // Not kept: the next job makes its own.
      }
    }
    // The last stream queues the reconstruction before it is counted out, so
    // that decode_gof() never sees the GOF finished in between.
    if (p->remaining == 1) maybe_submit_reconstruction(p, 1);
    --p->remaining;
    pipeline_changed_.notify_all();
  });
}

void Decoder::Impl::maybe_submit_reconstruction(const std::shared_ptr<Pending>& p, uint32_t running) {
  // `running`: 1 from the last stream's job (counted out right after), 0
  // where frame 0 arrives after every stream is done.
  if (p->reconstructing || p->taken || p->cancelled || p->broken || p->out_of_memory || !p->status.ok() ||
      !p->first_frame_known || p->remaining != running) {
    return;
  }
  p->reconstructing = true;
  ++p->remaining;
  // First in the queue: decode_gof() waits for it while the next GOF's
  // streams are queued behind.
  pool_->submit_first([this, p] {
    bool ran = false;
    {
      std::lock_guard lock(pipeline_mutex_);
      ran = !p->cancelled && !p->taken;
    }
    bool ok = false;
    if (ran) {
      try {
        // Every stream is done: their results are read-only from here.
        if (p->decoding->status().ok()) {
          reconstruct(*p, p->frames);
          ok = true;
        }
      } catch (...) {
        // bad_alloc: decode_gof() reconstructs (and reports) on its own.
      }
    }
    std::lock_guard lock(pipeline_mutex_);
    p->reconstructed = ok;
    --p->remaining;
    pipeline_changed_.notify_all();
  });
}

void Decoder::Impl::reconstruct(const Pending& p, HugeVector<float>& frames) const {
  const GofLayout layout = gof_layout_for(header_, p.g);
  // Every frame is written (without a look-ahead the last is not used).
  frames.resize((size_t{layout.frames} + 1) * info_.floats_per_frame());
  reconstruct_gof(layout, p.decoding->payload, value_shift(header_), p.labels,
                  p.g == 0 ? std::span<const float>() : std::span<const float>(p.first_frame), frames);
}

std::shared_ptr<Decoder::Impl::Pending> Decoder::Impl::start_pending(uint32_t g, std::span<const uint8_t> labels_before,
                                                                     const std::shared_ptr<Pending>& previous) {
  auto p = std::make_shared<Pending>();
  p->g = g;
  auto bytes = read_gof_chunk(g, std::move(spare_bytes_));
  spare_bytes_.clear();
  if (!bytes.ok()) {
    p->status = std::move(bytes).take_status();
    return p;
  }
  p->bytes = std::move(*bytes);
  auto d = start_gof_decoding(p->bytes, header_, g, labels_before, graph_, DecodeDepth::kAll, std::move(spare_q_));
  spare_q_.clear();
  if (!d.ok()) {
    p->status = std::move(d).take_status().context(
        fmt::format("{}: GOF {} (offset {})", source_->name(), g, tail_.gof_offsets[g]));
    return p;
  }
  p->decoding = std::move(*d);
  p->frames = std::move(spare_frames_);
  spare_frames_.clear();
  const GofPayload& payload = p->decoding->payload;
  if (payload.cluster_mode == ClusterMode::kNew) p->labels = payload.labels;
  if (payload.cluster_mode == ClusterMode::kPrevious) p->labels.assign(labels_before.begin(), labels_before.end());
  const uint32_t streams = static_cast<uint32_t>(p->decoding->streams.size());
  p->remaining = streams;
  // HF streams at once, costliest first; the LF stream once frame 0 is known.
  std::vector<uint32_t> hf(streams - 1);
  std::iota(hf.begin(), hf.end(), 1u);
  std::stable_sort(hf.begin(), hf.end(), [&](uint32_t a, uint32_t b) {
    return p->decoding->cost(a, header_.vertex_count) > p->decoding->cost(b, header_.vertex_count);
  });
  std::lock_guard lock(pipeline_mutex_);
  bool submit_lf = !lf_refers_to_first_frame(header_);
  if (g == 0) {
    p->first_frame_known = true;
  } else if (!previous) {
    p->first_frame = first_frame_;  // prepare_first_frame(g) set it
    p->first_frame_known = true;
  } else if (previous->lf_done) {
    p->first_frame = lookahead_frame(previous->decoding->payload, info_.floats_per_frame(), value_shift(header_));
    p->first_frame_known = true;
  } else if (previous->lf_failed) {
    // No frame 0: decode_gof(g) will take the sequential way.
    p->broken = true;
    --p->remaining;
    submit_lf = false;
  } else {
    previous->next = p;  // its LF job sets frame 0 and starts this LF stream
  }
  if (p->first_frame_known) {
    p->decoding->set_first_frame(p->first_frame);
    submit_lf = true;
  }
  for (uint32_t k : hf) submit_stream(p, k);
  if (submit_lf) submit_stream(p, 0);
  return p;
}

StatusOr<std::span<const float>> Decoder::Impl::decode_gof_pipelined(uint32_t g) {
  const size_t stride = info_.floats_per_frame();
  const GofLayout layout = gof_layout_for(header_, g);
  // The frames handed out last are no longer read (current_ is -1): their
  // buffer serves the next GOF the pool reconstructs.
  if (spare_frames_.empty()) std::swap(spare_frames_, frames_);
  std::shared_ptr<Pending> p;
  {
    std::lock_guard lock(pipeline_mutex_);
    if (!pipeline_.empty() && pipeline_.front()->g == g && !pipeline_.front()->broken) p = pipeline_.front();
  }
  if (!p) {
    cancel_pipeline();
    // A jump (or the first GOF): what g depends on, the way of the
    // sequential decoder.
    MESHSEQ_RETURN_IF_ERROR(prepare_first_frame(g));
    if (g > 0 && header_.clusters > 1 && labels_for_ != int64_t{g} - 1) {
      MESHSEQ_RETURN_IF_ERROR(prepare_labels(g - 1));
    }
    p = start_pending(g, labels_, nullptr);
    std::lock_guard lock(pipeline_mutex_);
    pipeline_.push_back(p);
  }
  {
    // Decode g + 1 ahead, then wait for g.
    std::unique_lock lock(pipeline_mutex_);
    const bool ahead = p->status.ok() && g + 1 < gof_count() && pipeline_.size() == 1;
    lock.unlock();
    if (ahead) {
      // Memory for the next GOF that cannot be had is not this GOF's error:
      // without it, g + 1 decodes when asked for.
      std::shared_ptr<Pending> n;
      try {
        n = start_pending(g + 1, p->labels, p);
      } catch (...) {
        n = nullptr;
      }
      lock.lock();
      if (n) {
        pipeline_.push_back(std::move(n));
      } else {
        p->next.reset();
      }
      lock.unlock();
    }
    lock.lock();
    pipeline_changed_.wait(lock, [&] { return p->remaining == 0; });
    p->taken = true;
    pipeline_.pop_front();
  }
  if (!p->status.ok()) {
    cancel_pipeline();
    return p->status;
  }
  if (p->out_of_memory)
    return Status(StatusCode::kOutOfMemory, fmt::format("{}: GOF {}: out of memory", source_->name(), g));
  if (Status s = p->decoding->status(); !s.ok()) {
    cancel_pipeline();
    return s.context(fmt::format("{}: GOF {} (offset {})", source_->name(), g, tail_.gof_offsets[g]));
  }
  labels_ = p->labels;
  labels_for_ = g;
  if (p->reconstructed) {
    std::swap(frames_, p->frames);
    if (spare_frames_.empty()) std::swap(spare_frames_, p->frames);
  } else {
    reconstruct(*p, frames_);
  }
  // Its quantized values' buffer and its chunk's serve the GOF after next
  // (every job of p is done: nothing reads them any more).
  spare_q_ = std::move(p->decoding->payload.q);
  spare_bytes_ = std::move(p->bytes);
  if (layout.has_lookahead) {
    first_frame_.assign(frames_.end() - static_cast<std::ptrdiff_t>(stride), frames_.end());
    first_frame_for_ = g + 1;
  }
  current_ = g;
  return std::span<const float>(frames_).first(size_t{layout.frames} * stride);
}

StatusOr<std::span<const float>> Decoder::Impl::decode_gof_unguarded(uint32_t g) {
  if (g >= gof_count()) return InvalidArgument("{}: GOF {} of {}", source_->name(), g, gof_count());
  const size_t stride = info_.floats_per_frame();
  const GofLayout layout = gof_layout_for(header_, g);
  if (current_ != int64_t{g} && !pool_tried_) {
    pool_tried_ = true;
#if !defined(__EMSCRIPTEN__)
    const uint64_t gof_bytes = (uint64_t{header_.gof_size} + 1) * stride * sizeof(int32_t);
    const unsigned threads = limits_.threads ? limits_.threads : std::thread::hardware_concurrency();
    if (threads > 1 && gof_count() > 1 && gof_bytes <= kPipelineGofBytes) pool_ = WorkerPool::create(threads);
#endif
  }
  if (current_ != int64_t{g} && pool_) {
    current_ = -1;
    return decode_gof_pipelined(g);
  }
  if (current_ != int64_t{g}) {
    current_ = -1;
    MESHSEQ_RETURN_IF_ERROR(prepare_first_frame(g));
    // Labels in force before g (for kPrevious), then this chunk.
    if (g > 0 && header_.clusters > 1 && labels_for_ != int64_t{g} - 1) {
      MESHSEQ_RETURN_IF_ERROR(prepare_labels(g - 1));
    }
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_gof_chunk(g));
    auto p = decode_gof_payload(bytes, header_, g, labels_, graph_,
                                g == 0 ? std::span<const float>() : std::span<const float>(first_frame_),
                                DecodeDepth::kAll, limits_.threads);
    if (!p.ok())
      return std::move(p).take_status().context(
          fmt::format("{}: GOF {} (offset {})", source_->name(), g, tail_.gof_offsets[g]));
    if (p->cluster_mode == ClusterMode::kNew) labels_ = std::move(p->labels);
    if (p->cluster_mode == ClusterMode::kSingle) labels_.clear();
    labels_for_ = g;
    frames_.assign((size_t{layout.frames} + 1) * stride, 0.0f);
    reconstruct_gof(layout, *p, value_shift(header_), labels_,
                    g == 0 ? std::span<const float>() : std::span<const float>(first_frame_), frames_);
    if (layout.has_lookahead) {
      first_frame_.assign(frames_.end() - static_cast<std::ptrdiff_t>(stride), frames_.end());
      first_frame_for_ = g + 1;
    }
    current_ = g;
  }
  return std::span<const float>(frames_).first(size_t{layout.frames} * stride);
}

Status Decoder::Impl::read_frame(uint32_t index, std::span<float> xyz) {
  if (index >= info_.frame_count || xyz.size() != info_.floats_per_frame()) {
    return InvalidArgument("{}: frame {} of {} requested", source_->name(), index, info_.frame_count);
  }
  const uint32_t g = index / header_.gof_size;
  MESHSEQ_ASSIGN_OR_RETURN(std::span<const float> frames, decode_gof(g));
  const size_t stride = info_.floats_per_frame();
  const size_t local = index - g * header_.gof_size;
  std::copy_n(frames.begin() + static_cast<std::ptrdiff_t>(local * stride), stride, xyz.begin());
  return {};
}

StatusOr<std::span<const float>> Decoder::Impl::read_block(uint32_t index, uint32_t* first) {
  if (index >= info_.frame_count) {
    return InvalidArgument("{}: frame {} of {} requested", source_->name(), index, info_.frame_count);
  }
  const uint32_t g = index / header_.gof_size;
  *first = g * header_.gof_size;
  return decode_gof(g);
}

StatusOr<BitReport> Decoder::Impl::report() const {
  return no_throw(source_->name(), [&] { return report_unguarded(); });
}

StatusOr<BitReport> Decoder::Impl::report_unguarded() const {
  BitReport r;
  PartBits& bits = r.parts;
  bits.connectivity = 8 * (connectivity_bytes_ - permutation_bytes_);
  bits.permutation = 8 * permutation_bytes_;
  bits.hf.assign(header_.levels, 0);
  for (uint32_t g = 0; g < gof_count(); ++g) {
    MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_gof_chunk(g));
    auto p = decode_gof_payload(bytes, header_, g, {}, graph_, {}, DecodeDepth::kFraming);
    if (!p.ok()) return std::move(p).take_status().context(fmt::format("{}: GOF {}", source_->name(), g));
    GofReport gof;
    gof.first_frame = p->first_frame;
    gof.frames = p->frames;
    gof.bytes = bytes.size() + kChunkOverhead;
    gof.steps = p->steps;
    gof.compensation_bytes = p->label_bytes + p->displacement_bytes;
    gof.lf_bytes = p->lf_bytes;
    gof.hf_bytes.assign(p->hf_bytes.begin(), p->hf_bytes.end());
    bits.compensation += 8 * gof.compensation_bytes;
    bits.lf += 8 * gof.lf_bytes;
    for (size_t j = 0; j < gof.hf_bytes.size(); ++j) bits.hf[j] += 8 * gof.hf_bytes[j];
    r.gofs.push_back(std::move(gof));
  }
  if (tail_.model_offset != 0) {
    std::vector<uint8_t> payload;
    uint64_t next = 0;
    MESHSEQ_RETURN_IF_ERROR(read_chunk(*source_, tail_.model_offset, ChunkType::kModel, &payload, &next));
    bits.model = 8 * (payload.size() + kChunkOverhead);
    auto model = parse_model(payload, gof_count(), header_.levels);
    if (!model.ok()) return std::move(model).take_status().context(source_->name());
    r.model = std::move(*model);
    for (SubbandReport& s : r.model) {
      const GofSteps& steps = r.gofs[s.gof].steps;
      s.step = s.level == 0 ? steps.lf[s.axis] : steps.hf[s.level - 1][s.axis];
      r.model_rate_fits = r.model_rate_fits || s.rate_sigma > 0;
    }
  }
  bits.header = 8 * source_->size() - bits.total();
  return r;
}

// The public Decoder: its Impl, and the frames of a GOF as frames.

Decoder::Decoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Decoder::Decoder(Decoder&&) noexcept = default;
Decoder& Decoder::operator=(Decoder&&) noexcept = default;
Decoder::~Decoder() = default;

StatusOr<Decoder> Decoder::open(std::span<const uint8_t> bytes, const DecodeOptions& options, const std::string& name) {
  MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<Impl> impl,
                           Impl::open(std::make_unique<MemoryByteSource>(bytes, name), options));
  return Decoder(std::move(impl));
}

StatusOr<Decoder> Decoder::open_file(const std::string& path, const DecodeOptions& options) {
  MESHSEQ_ASSIGN_OR_RETURN(InputFile file, InputFile::open(path));
  MESHSEQ_ASSIGN_OR_RETURN(std::unique_ptr<Impl> impl,
                           Impl::open(std::make_unique<InputFile>(std::move(file)), options));
  return Decoder(std::move(impl));
}

const Header& Decoder::header() const { return impl_->header(); }
uint64_t Decoder::bytes() const { return impl_->bytes(); }
std::span<const Triangle> Decoder::faces() const { return impl_->connectivity().triangles; }
const SequenceInfo& Decoder::info() const { return impl_->info(); }
const Connectivity* Decoder::connectivity() const { return &impl_->connectivity(); }
StatusOr<std::span<const float>> Decoder::decode_gof(uint32_t g) { return impl_->decode_gof(g); }
Status Decoder::read_frame(uint32_t index, std::span<float> xyz) { return impl_->read_frame(index, xyz); }
StatusOr<std::span<const float>> Decoder::read_block(uint32_t index, uint32_t* first) {
  return impl_->read_block(index, first);
}
StatusOr<BitReport> Decoder::report() const { return impl_->report(); }

}  // namespace meshseq
