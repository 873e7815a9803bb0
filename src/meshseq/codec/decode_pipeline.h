// Decoding one GOF of a file, on the calling thread (decode_gof_now()) or
// on worker threads ahead of the reader (DecodePipeline).
//
// The pipeline: while GOF g is returned (and its frames written), the
// entropy-coded streams of g + 1 decode on a pool of worker threads (one per
// core), the costliest first, and the pool then reconstructs g + 1, so both
// cores stay busy (the streams are most of the work). The LF stream of g + 1
// starts when that of g has given its look-ahead frame (the only dependency
// between chunks). Errors of a GOF decoded ahead are reported when that GOF
// is asked for, with the message decode_gof_now() gives.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/format/container.h"
#include "meshseq/codec/gof_coder.h"
#include "meshseq/core/file.h"
#include "meshseq/core/huge_pages.h"
#include "meshseq/core/parallel.h"

namespace meshseq::codec {

// What decoding a GOF needs of its file.
struct CodedFile {
  const ByteSource* source = nullptr;
  FileHeader header;
  FileTail tail;  // where the chunks are
  CodingGraph graph;
  unsigned threads = 0;  // DecodeOptions::threads

  size_t stride() const { return size_t{header.vertex_count} * 3; }
  // GOF g's chunk payload; `buffer`: storage to reuse (its capacity), or empty.
  StatusOr<std::vector<uint8_t>> read_gof_chunk(uint32_t g, std::vector<uint8_t> buffer = {}) const;
  // "file: GOF g (offset o)": what a GOF's errors are prefixed with.
  std::string gof_context(uint32_t g) const;
};

// GOF g decoded and reconstructed here (its streams at once, up to
// file.threads): `labels` holds the labels in force before g and receives
// those after it; `first_frame` is the decoded frame 0 of g (empty for
// GOF 0); `frames` receives (frames + 1) x 3V floats.
Status decode_gof_now(const CodedFile& file, uint32_t g, std::vector<uint8_t>& labels,
                      std::span<const float> first_frame, HugeVector<float>& frames);

class DecodePipeline {
 public:
  // Null where it would not help or cannot run: one thread, one GOF, GOFs
  // too large to hold two, no thread to be had (and always in WASM).
  static std::unique_ptr<DecodePipeline> create(const CodedFile& file, unsigned threads);
  ~DecodePipeline();

  // As decode_gof_now(), and starts g + 1 ahead. When g is not the GOF
  // decoding ahead (the first GOF, a jump), `prepare` is called first: it
  // sets `labels` and `first_frame` for g. `frames` is the buffer handed out
  // before, which the pipeline may keep and replace.
  Status decode(uint32_t g, const std::function<Status()>& prepare, std::vector<uint8_t>& labels,
                const std::vector<float>& first_frame, HugeVector<float>& frames);
  // Drops what is decoding ahead (after an allocation failed midway).
  void cancel();

 private:
  explicit DecodePipeline(const CodedFile& file) : file_(file) {}
  struct Pending;
  std::shared_ptr<Pending> start(uint32_t g, std::span<const uint8_t> labels_before, std::span<const float> first_frame,
                                 const std::shared_ptr<Pending>& previous);
  // With mutex_ held: links `p` to the previous GOF's LF stream, or takes
  // frame 0 from it; whether p's LF stream can be submitted now.
  bool link_first_frame(Pending& p, std::span<const float> first_frame, const std::shared_ptr<Pending>& previous,
                        const std::shared_ptr<Pending>& self);
  void submit_stream(const std::shared_ptr<Pending>& p, uint32_t k);
  // With mutex_ held: the LF job of `p` hands frame 0 (or its failure) to
  // the next GOF.
  void hand_over(const std::shared_ptr<Pending>& next, bool ok, std::vector<float>& lookahead);
  // With mutex_ held: queues the reconstruction of `p` on the pool once
  // every stream is decoded and frame 0 is known.
  void maybe_submit_reconstruction(const std::shared_ptr<Pending>& p, uint32_t running);
  // The outcome of a GOF whose jobs are all done, into `labels` and `frames`.
  Status take(Pending& p, std::vector<uint8_t>& labels, HugeVector<float>& frames);

  const CodedFile& file_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::shared_ptr<Pending>> pending_;                // consecutive GOFs, at most 2
  HugeVector<int32_t> spare_q_;                                 // a done GOF's buffer, reused
  HugeVector<float> spare_frames_;                              // frames of a GOF handed out before, reused
  std::vector<uint8_t> spare_bytes_;                            // a done GOF's chunk, reused (fresh pages cost faults)
  std::vector<std::unique_ptr<SpatialScratch>> spare_scratch_;  // the jobs', reused
  std::unique_ptr<WorkerPool> pool_;                            // last: stopped before the rest goes
};

}  // namespace meshseq::codec
