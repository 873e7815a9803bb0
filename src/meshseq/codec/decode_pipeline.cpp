#include "meshseq/codec/decode_pipeline.h"

#include <algorithm>
#include <numeric>
#include <thread>

#include "meshseq/codec/quantization.h"
#include "meshseq/codec/reconstruction.h"

namespace meshseq::codec {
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

// The labels in force after a chunk: its own, those before it, or none.
void update_labels(GofPayload& p, std::vector<uint8_t>& labels) {
  if (p.cluster_mode == ClusterMode::kNew) labels = std::move(p.labels);
  if (p.cluster_mode == ClusterMode::kSingle) labels.clear();
}

// Inverse transform of a decoded GOF into `frames` (resized to frames + 1;
// every frame is written, without a look-ahead the last is not used).
void reconstruct(const CodedFile& file, uint32_t g, const GofPayload& payload, std::span<const uint8_t> labels,
                 std::span<const float> first_frame, HugeVector<float>& frames) {
  const GofLayout layout = gof_layout_for(file.header, g);
  frames.resize((size_t{layout.frames} + 1) * file.stride());
  reconstruct_gof(layout, payload, value_shift(file.header), labels, g == 0 ? std::span<const float>() : first_frame,
                  frames);
}

}  // namespace

StatusOr<std::vector<uint8_t>> CodedFile::read_gof_chunk(uint32_t g, std::vector<uint8_t> buffer) const {
  std::vector<uint8_t> payload = std::move(buffer);
  MESHSEQ_RETURN_IF_ERROR(codec::read_gof_chunk(*source, tail, g, &payload));
  return payload;
}

std::string CodedFile::gof_context(uint32_t g) const {
  return fmt::format("{}: GOF {} (offset {})", source->name(), g, tail.gof_offsets[g]);
}

Status decode_gof_now(const CodedFile& file, uint32_t g, std::vector<uint8_t>& labels,
                      std::span<const float> first_frame, HugeVector<float>& frames) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, file.read_gof_chunk(g));
  auto p = decode_gof_payload(bytes, file.header, g, labels, file.graph,
                              g == 0 ? std::span<const float>() : first_frame, DecodeDepth::kAll, file.threads);
  if (!p.ok()) return std::move(p).take_status().context(file.gof_context(g));
  update_labels(*p, labels);
  reconstruct(file, g, *p, labels, first_frame, frames);
  return {};
}

// A GOF of the pipeline. Set at creation (then read-only): g, status (of
// reading and parsing the chunk), bytes, decoding's parse, labels. Guarded by
// mutex_: remaining, next, lf_done, lf_failed, first_frame(_known),
// out_of_memory, reconstructing, reconstructed, taken; a stream's job alone
// writes its frames, the reconstruction job alone `frames` (until taken).
struct DecodePipeline::Pending {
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
  // run or failed, decode() reconstructs on its own thread.
  bool reconstructing = false, reconstructed = false;
  bool taken = false;           // decode() has it: nothing more starts
  HugeVector<float> frames;     // (frames + 1) x 3V, once reconstructed
  std::weak_ptr<Pending> next;  // g + 1, whose LF waits for this one's
};

std::unique_ptr<DecodePipeline> DecodePipeline::create([[maybe_unused]] const CodedFile& file,
                                                       [[maybe_unused]] unsigned threads) {
#if MESHSEQ_HAS_THREADS
  const uint64_t gof_bytes = (uint64_t{file.header.gof_size} + 1) * file.stride() * sizeof(int32_t);
  const unsigned workers = threads ? threads : std::thread::hardware_concurrency();
  if (workers > 1 && file.header.gof_count() > 1 && gof_bytes <= kPipelineGofBytes) {
    std::unique_ptr<DecodePipeline> p(new DecodePipeline(file));
    p->pool_ = WorkerPool::create(workers);
    if (p->pool_) return p;
  }
#endif
  return nullptr;
}

DecodePipeline::~DecodePipeline() {
  cancel();
  pool_.reset();
}

void DecodePipeline::cancel() {
  std::lock_guard lock(mutex_);
  for (auto& p : pending_) p->cancelled = true;
  pending_.clear();
}

void DecodePipeline::submit_stream(const std::shared_ptr<Pending>& p, uint32_t k) {
  pool_->submit([this, p, k] {
    bool ok = false, out_of_memory = false, ran = false;
    std::unique_ptr<SpatialScratch> scratch;
    {
      std::lock_guard lock(mutex_);
      ran = !p->cancelled;
      if (!spare_scratch_.empty()) scratch = std::move(spare_scratch_.back()), spare_scratch_.pop_back();
    }
    if (ran) {
      try {
        if (!scratch) scratch = std::make_unique<SpatialScratch>();
        ok = p->decoding->decode(k, file_.graph, scratch.get());
      } catch (...) {
        // bad_alloc or length_error: no exception may leave a worker.
        out_of_memory = true;
      }
    }
    std::vector<float> lookahead;
    std::shared_ptr<Pending> next;
    if (k == 0) {
      // lf_done and the link to the next GOF are read and written in one
      // step, which start() matches under the same lock: either it sees the
      // LF done and takes frame 0 itself, or it has linked `next` before this
      // reads it. (Marking the LF done only later lost the hand-over when the
      // next GOF linked itself in between: its frame 0 stayed unknown.)
      std::unique_lock lock(mutex_);
      p->lf_done = ok;
      p->lf_failed = !ok;
      next = p->next.lock();
      lock.unlock();
      if (ok && next) {
        try {
          lookahead = lookahead_frame(p->decoding->payload, file_.stride(), value_shift(file_.header));
        } catch (...) {
          ok = false, out_of_memory = true;
        }
      }
    }
    std::lock_guard lock(mutex_);
    if (k == 0) hand_over(next, ok, lookahead);
    if (out_of_memory) p->out_of_memory = true;
    if (scratch) {
      try {
        spare_scratch_.push_back(std::move(scratch));
      } catch (...) {
        // Not kept: the next job makes its own.
      }
    }
    // The last stream queues the reconstruction before it is counted out, so
    // that decode() never sees the GOF finished in between.
    if (p->remaining == 1) maybe_submit_reconstruction(p, 1);
    --p->remaining;
    changed_.notify_all();
  });
}

void DecodePipeline::hand_over(const std::shared_ptr<Pending>& next, bool ok, std::vector<float>& lookahead) {
  if (!next || next->cancelled || !next->status.ok() || next->first_frame_known) return;
  if (ok) {
    next->first_frame = std::move(lookahead);
    next->first_frame_known = true;
    if (lf_refers_to_first_frame(file_.header)) {
      next->decoding->set_first_frame(next->first_frame);
      submit_stream(next, 0);
    } else {
      // Its streams may all be done already (paper profile).
      maybe_submit_reconstruction(next, 0);
    }
  } else if (lf_refers_to_first_frame(file_.header)) {
    // Its LF stream will never run.
    next->broken = true;
    --next->remaining;
  } else {
    next->broken = true;
  }
}

void DecodePipeline::maybe_submit_reconstruction(const std::shared_ptr<Pending>& p, uint32_t running) {
  // `running`: 1 from the last stream's job (counted out right after), 0
  // where frame 0 arrives after every stream is done.
  if (p->reconstructing || p->taken || p->cancelled || p->broken || p->out_of_memory || !p->status.ok() ||
      !p->first_frame_known || p->remaining != running) {
    return;
  }
  p->reconstructing = true;
  ++p->remaining;
  // First in the queue: decode() waits for it while the next GOF's streams
  // are queued behind.
  pool_->submit_first([this, p] {
    bool ran = false;
    {
      std::lock_guard lock(mutex_);
      ran = !p->cancelled && !p->taken;
    }
    bool ok = false;
    if (ran) {
      try {
        // Every stream is done: their results are read-only from here.
        if (p->decoding->decoded()) {
          reconstruct(file_, p->g, p->decoding->payload, p->labels, p->first_frame, p->frames);
          ok = true;
        }
      } catch (...) {
        // bad_alloc: decode() reconstructs (and reports) on its own.
      }
    }
    std::lock_guard lock(mutex_);
    p->reconstructed = ok;
    --p->remaining;
    changed_.notify_all();
  });
}

std::shared_ptr<DecodePipeline::Pending> DecodePipeline::start(uint32_t g, std::span<const uint8_t> labels_before,
                                                               std::span<const float> first_frame,
                                                               const std::shared_ptr<Pending>& previous) {
  auto p = std::make_shared<Pending>();
  p->g = g;
  auto bytes = file_.read_gof_chunk(g, std::move(spare_bytes_));
  spare_bytes_.clear();
  if (!bytes.ok()) {
    p->status = std::move(bytes).take_status();
    return p;
  }
  p->bytes = std::move(*bytes);
  auto d =
      start_gof_decoding(p->bytes, file_.header, g, labels_before, file_.graph, DecodeDepth::kAll, std::move(spare_q_));
  spare_q_.clear();
  if (!d.ok()) {
    p->status = std::move(d).take_status().context(file_.gof_context(g));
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
  const uint32_t vertices = file_.header.vertex_count;
  std::stable_sort(hf.begin(), hf.end(), [&](uint32_t a, uint32_t b) {
    return p->decoding->cost(a, vertices) > p->decoding->cost(b, vertices);
  });
  std::lock_guard lock(mutex_);
  const bool submit_lf = link_first_frame(*p, first_frame, previous, p);
  for (uint32_t k : hf) submit_stream(p, k);
  if (submit_lf) submit_stream(p, 0);
  return p;
}

bool DecodePipeline::link_first_frame(Pending& p, std::span<const float> first_frame,
                                      const std::shared_ptr<Pending>& previous, const std::shared_ptr<Pending>& self) {
  bool submit_lf = !lf_refers_to_first_frame(file_.header);
  if (p.g == 0) {
    p.first_frame_known = true;
  } else if (!previous) {
    p.first_frame.assign(first_frame.begin(), first_frame.end());
    p.first_frame_known = true;
  } else if (previous->lf_done) {
    p.first_frame = lookahead_frame(previous->decoding->payload, file_.stride(), value_shift(file_.header));
    p.first_frame_known = true;
  } else if (previous->lf_failed) {
    // No frame 0: decode(g) will take the way of a jump.
    p.broken = true;
    --p.remaining;
    submit_lf = false;
  } else {
    previous->next = self;  // its LF job sets frame 0 and starts this LF stream
  }
  if (p.first_frame_known) {
    p.decoding->set_first_frame(p.first_frame);
    submit_lf = true;
  }
  return submit_lf;
}

Status DecodePipeline::decode(uint32_t g, const std::function<Status()>& prepare, std::vector<uint8_t>& labels,
                              const std::vector<float>& first_frame, HugeVector<float>& frames) {
  // The frames handed out last are no longer read: their buffer serves the
  // next GOF the pool reconstructs.
  if (spare_frames_.empty()) std::swap(spare_frames_, frames);
  std::shared_ptr<Pending> p;
  {
    std::lock_guard lock(mutex_);
    if (!pending_.empty() && pending_.front()->g == g && !pending_.front()->broken) p = pending_.front();
  }
  if (!p) {
    // A jump (or the first GOF): what g depends on, then g.
    cancel();
    MESHSEQ_RETURN_IF_ERROR(prepare());
    p = start(g, labels, first_frame, nullptr);
    std::lock_guard lock(mutex_);
    pending_.push_back(p);
  }
  // Decode g + 1 ahead, then wait for g.
  std::unique_lock lock(mutex_);
  const bool ahead = p->status.ok() && g + 1 < file_.header.gof_count() && pending_.size() == 1;
  lock.unlock();
  if (ahead) {
    // Memory for the next GOF that cannot be had is not this GOF's error:
    // without it, g + 1 decodes when asked for.
    std::shared_ptr<Pending> n;
    try {
      n = start(g + 1, p->labels, {}, p);
    } catch (...) {
      n = nullptr;
    }
    lock.lock();
    if (n) {
      pending_.push_back(std::move(n));
    } else {
      p->next.reset();
    }
    lock.unlock();
  }
  lock.lock();
  changed_.wait(lock, [&] { return p->remaining == 0; });
  p->taken = true;
  pending_.pop_front();
  lock.unlock();
  return take(*p, labels, frames);
}

Status DecodePipeline::take(Pending& p, std::vector<uint8_t>& labels, HugeVector<float>& frames) {
  if (!p.status.ok()) {
    cancel();
    return p.status;
  }
  if (p.out_of_memory) {
    return Status(StatusCode::kOutOfMemory, fmt::format("{}: GOF {}: out of memory", file_.source->name(), p.g));
  }
  if (Status s = p.decoding->status(file_.graph); !s.ok()) {
    cancel();
    return s.context(file_.gof_context(p.g));
  }
  labels = p.labels;
  if (p.reconstructed) {
    std::swap(frames, p.frames);
    if (spare_frames_.empty()) std::swap(spare_frames_, p.frames);
  } else {
    reconstruct(file_, p.g, p.decoding->payload, p.labels, p.first_frame, frames);
  }
  // Its quantized values' buffer and its chunk's serve the GOF after next
  // (every job of p is done: nothing reads them any more).
  spare_q_ = std::move(p.decoding->payload.q);
  spare_bytes_ = std::move(p.bytes);
  return {};
}

}  // namespace meshseq::codec
