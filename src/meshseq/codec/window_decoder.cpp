#include "meshseq/codec/window_decoder.h"

#include <algorithm>

#if MESHSEQ_HAS_THREADS
#include <thread>
#endif

namespace meshseq::codec {
namespace {

// A block is about this many floats (2 MB): big enough that handing one
// over costs nothing beside making it, small enough to stay in the cache
// while the caller writes it.
constexpr size_t kBlockFloats = size_t{1} << 19;
// Parts of a synthesis (vertex ranges of whole tiles) that threads share.
constexpr uint32_t kSynthesisParts = 8;

// Frames [first, last) of `f` into `out`, in parts of whole tiles of vertices.
std::shared_ptr<SharedJob> synthesis_job(const WindowFields& f, uint32_t first, uint32_t last, float* out) {
  const uint32_t parts = synthesis_parts(f.vertices, kSynthesisParts);
  return std::make_shared<SharedJob>(parts, [&f, first, last, out, parts](uint32_t i) {
    const auto [begin, end] = synthesis_part(f.vertices, i, parts);
    f.synthesize(first, last, begin, end, out);
  });
}

}  // namespace

struct WindowDecoder::Fields {
  uint32_t window = 0;
  std::unique_ptr<WindowFieldsDecoding> decoding;
  std::shared_ptr<SharedJob> job;  // shared with the workers it is submitted to
  bool finished = false;
  Status status;

  // Waits for (and helps with) the decoding; then `status` says how it went.
  // An allocation that failed on a worker is thrown here (by SharedJob).
  void finish() {
    if (finished) return;
    job->finish();
    finished = true;
    status = decoding->finish();
  }
};

struct WindowDecoder::Block {
  uint32_t window = UINT32_MAX;
  uint32_t index = 0;  // of the block in its window
  uint32_t first = 0;  // its first frame, in the window
  uint32_t frames = 0;
  HugeBuffer<float> data;          // frames x 3V, written in full by the synthesis
  std::shared_ptr<SharedJob> job;  // shared with the workers it is submitted to
};

WindowDecoder::WindowDecoder(const CodedFile& file, [[maybe_unused]] unsigned threads) : file_(file) {
  const size_t stride = std::max<size_t>(1, file.stride());
  block_frames_ = static_cast<uint32_t>(std::clamp<size_t>(kBlockFloats / stride, 1, file.header.gof_size));
#if MESHSEQ_HAS_THREADS
  const unsigned cores = threads ? threads : std::thread::hardware_concurrency();
  if (cores > 1) pool_ = WorkerPool::create(cores - 1);
#endif
}

WindowDecoder::~WindowDecoder() { pool_.reset(); }

void WindowDecoder::submit(const std::shared_ptr<SharedJob>& job, bool ahead) {
  if (!pool_) return;
  // Each worker takes parts; one that starts after the last part is done
  // finds none (the job lives until then).
  for (size_t t = 0; t < pool_->threads(); ++t) {
    if (ahead) {
      pool_->submit([job] { job->run(); });
    } else {
      pool_->submit_first([job] { job->run(); });
    }
  }
}

StatusOr<std::unique_ptr<WindowDecoder::Fields>> WindowDecoder::start_fields(uint32_t g, bool ahead) {
  MESHSEQ_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, file_.read_gof_chunk(g));
  MESHSEQ_ASSIGN_OR_RETURN(
      std::unique_ptr<WindowFieldsDecoding> decoding,
      WindowFieldsDecoding::start(std::move(bytes), file_.header, g, file_.graph, file_.gof_context(g)));
  auto f = std::make_unique<Fields>();
  f->window = g;
  f->decoding = std::move(decoding);
  Fields* self = f.get();
  f->job = std::make_shared<SharedJob>(WindowFieldsDecoding::kParts,
                                       [self](uint32_t part) { self->decoding->run_part(part); });
  submit(f->job, ahead);
  return f;
}

StatusOr<const WindowFields*> WindowDecoder::fields_for(uint32_t g) {
  if (!fields_ || fields_->window != g) {
    fields_.reset();
    if (next_fields_ && next_fields_->window == g) {
      fields_ = std::move(next_fields_);
    } else {
      MESHSEQ_ASSIGN_OR_RETURN(fields_, start_fields(g, false));
    }
  }
  fields_->finish();
  if (!fields_->status.ok()) {
    Status s = fields_->status;
    fields_.reset();
    return s;
  }
  return &fields_->decoding->fields;
}

void WindowDecoder::start_block(Block& block, uint32_t b, bool ahead) {
  const WindowFields& f = fields_->decoding->fields;
  block.window = f.window;
  block.index = b;
  block.first = b * block_frames_;
  block.frames = std::min(block_frames_, f.frames - block.first);
  block.data.resize(size_t{block.frames} * file_.stride());
  block.job = synthesis_job(f, block.first, block.first + block.frames, block.data.data());
  submit(block.job, ahead);
  if (!ahead) block.job->finish();
}

void WindowDecoder::settle() {
  if (ahead_ && ahead_->job) {
    ahead_->job->finish();
    ahead_->job.reset();
    ahead_->window = UINT32_MAX;
  }
}

void WindowDecoder::start_ahead(uint32_t g, uint32_t b) {
  // One thread: everything is made when asked for. Without fields the
  // window's blocks are all made and the next window's decoding has started.
  if (!pool_ || !fields_) return;
  const WindowFields& f = fields_->decoding->fields;
  if (b + 1 < (f.frames + block_frames_ - 1) / block_frames_) {
    if (!ahead_) ahead_ = std::make_unique<Block>();
    start_block(*ahead_, b + 1, true);
    return;
  }
  if (g + 1 >= file_.header.gof_count() || (next_fields_ && next_fields_->window == g + 1)) return;
  if (next_fields_) next_fields_->finish();
  next_fields_.reset();
  // Every block of window g is made: its fields and the spare block's
  // buffer go before the next window's streams are decoded (a reader going
  // back decodes them again), so that what is held at any time is one
  // window's fields and decoding, and two blocks only once it synthesizes.
  fields_.reset();
  if (ahead_) ahead_->data = HugeBuffer<float>();
  // A failure is reported when the window is asked for (it is decoded again then).
  auto next = start_fields(g + 1, true);
  if (next.ok()) next_fields_ = std::move(*next);
}

StatusOr<std::span<const float>> WindowDecoder::read_block(uint32_t index, uint32_t* first) {
  const uint32_t g = index / file_.header.gof_size;
  const uint32_t b = (index - g * file_.header.gof_size) / block_frames_;
  if (block_ && block_->window == g && block_->index == b) {
    // Frames of the block handed out last (a reader frame by frame).
  } else if (ahead_ && ahead_->window == g && ahead_->index == b) {
    ahead_->job->finish();
    ahead_->job.reset();
    std::swap(block_, ahead_);
    ahead_->window = UINT32_MAX;  // the block handed out before: free for the next one
  } else {
    settle();
    MESHSEQ_RETURN_IF_ERROR(fields_for(g).status());
    if (!block_) block_ = std::make_unique<Block>();
    start_block(*block_, b, false);
    block_->job.reset();
  }
  if (!ahead_ || ahead_->window == UINT32_MAX) start_ahead(g, b);  // else b + 1 is under way
  *first = g * file_.header.gof_size + block_->first;
  return std::span<const float>(block_->data).first(size_t{block_->frames} * file_.stride());
}

Status WindowDecoder::decode_window(uint32_t g, HugeVector<float>& frames) {
  settle();
  MESHSEQ_ASSIGN_OR_RETURN(const WindowFields* f, fields_for(g));
  frames.resize(size_t{f->frames} * file_.stride());
  auto job = synthesis_job(*f, 0, f->frames, frames.data());
  submit(job, false);
  job->finish();
  return {};
}

}  // namespace meshseq::codec
