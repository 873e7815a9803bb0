// The decoder of a file coded with the trajectory KLT (format version 3),
// behind the public Decoder: each window's streams are decoded once into its
// fields (trajectory_klt.h), and frames are synthesized from them on demand,
// in blocks of a few frames, so that what a reader holds is the fields and
// two blocks, not a whole window of frames.
//
// Reading in order: while the caller uses block b (writes its frames), a
// worker thread synthesizes block b + 1, or after a window's last block
// decodes the next window's streams. Every piece of work is a SharedJob: the
// caller, when it needs a result, takes the parts not yet started, so both
// cores work on what is waited for and nothing waits for a worker that is
// busy elsewhere. Without a second core (or in WASM) everything runs on the
// caller's thread, in the same order, with the same result.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "meshseq/codec/decode_pipeline.h"
#include "meshseq/codec/trajectory_klt.h"
#include "meshseq/core/huge_pages.h"
#include "meshseq/core/parallel.h"
#include "meshseq/core/status.h"

namespace meshseq::codec {

class WindowDecoder {
 public:
  // `threads`: DecodeOptions::threads (0: one per core).
  WindowDecoder(const CodedFile& file, unsigned threads);
  ~WindowDecoder();
  WindowDecoder(const WindowDecoder&) = delete;
  WindowDecoder& operator=(const WindowDecoder&) = delete;

  // Every frame of window g (frames x 3V floats) into `frames`.
  Status decode_window(uint32_t g, HugeVector<float>& frames);
  // The block of frames holding frame `index` of the file, from frame *first
  // on; valid until the next call.
  StatusOr<std::span<const float>> read_block(uint32_t index, uint32_t* first);
  // Frames per block of window g's frames.
  uint32_t block_frames() const { return block_frames_; }

 private:
  struct Fields;  // a window's fields, decoding or decoded
  struct Block;   // frames of a window, synthesizing or made

  // The fields of window g, decoded (now, or waited for if decoding ahead).
  StatusOr<const WindowFields*> fields_for(uint32_t g);
  // Starts decoding window g's streams: on the worker when `ahead`.
  StatusOr<std::unique_ptr<Fields>> start_fields(uint32_t g, bool ahead);
  // Starts synthesizing block b of the current window into `block`.
  void start_block(Block& block, uint32_t b, bool ahead);
  // Hands `job` to the workers: behind what is queued when `ahead`, else
  // ahead of it (the caller waits for it).
  void submit(const std::shared_ptr<SharedJob>& job, bool ahead);
  // Waits for (and helps with) the work ahead, so that nothing runs on the
  // worker.
  void settle();
  // What to make while the caller uses block b of window g.
  void start_ahead(uint32_t g, uint32_t b);

  const CodedFile& file_;
  uint32_t block_frames_ = 1;
  std::unique_ptr<Fields> fields_;       // the window whose blocks are made
  std::unique_ptr<Fields> next_fields_;  // the next window's, decoding ahead
  std::unique_ptr<Block> block_;         // the block handed out last
  std::unique_ptr<Block> ahead_;         // the next block, synthesizing ahead
  std::unique_ptr<WorkerPool> pool_;     // last: stopped before the rest goes
};

}  // namespace meshseq::codec
