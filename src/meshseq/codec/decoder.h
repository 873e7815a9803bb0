// The decoder behind the public meshseq::Decoder (meshseq/meshseq.h): a .msq
// file decoded one GOF at a time; reading in order decodes each chunk once, a jump to frame k
// decodes the chunks its GOF depends on (the previous chunk's last LF value,
// and the cluster labels in force).
//
// With threads, reading in order decodes ahead: while GOF g is reconstructed
// and its frames returned, the entropy-coded streams of g + 1 decode on a
// pool of worker threads (one per core), so both cores stay busy (the
// streams are most of the work). The LF stream of g + 1 starts when that of
// g has given its look-ahead frame. Errors of a GOF decoded ahead are
// reported when that GOF is asked for, exactly as without the pipeline.
//
// Safe for untrusted input: every count is checked against the documented
// limits (DecodeOptions) and against the bytes that remain before anything
// is allocated; every chunk's CRC is verified before it is parsed; every
// failure is a Status naming the file and the byte offset or GOF. No
// exception leaves it: memory that cannot be had within those limits is a
// kOutOfMemory Status.
#pragma once

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "meshseq/codec/gof_coder.h"
#include "meshseq/core/parallel.h"
#include "meshseq/meshseq.h"

namespace meshseq {

// The implementation behind the public Decoder (meshseq/meshseq.h).
struct Decoder::Impl {
 public:
  ~Impl();
  static StatusOr<std::unique_ptr<Impl>> open(std::unique_ptr<ByteSource> source, const DecodeOptions& options);

  const SequenceInfo& info() const { return info_; }
  const Connectivity& connectivity() const { return connectivity_; }
  // The vertex order and neighbourhoods the geometry is coded in (tools and fuzz seeds).
  const codec::CodingGraph& coding_graph() const { return graph_; }
  const codec::FileHeader& file_header() const { return header_; }
  const Header& header() const { return public_header_; }
  uint32_t gof_count() const { return header_.gof_count(); }
  const std::string& name() const { return source_->name(); }
  uint64_t bytes() const { return source_->size(); }
  // Decodes GOF g (if it is not the current one) and returns its frames
  // (frames x 3V floats).
  StatusOr<std::span<const float>> decode_gof(uint32_t g);
  Status read_frame(uint32_t index, std::span<float> xyz);
  // The frames of the GOF that holds frame `index` (decode_gof()).
  StatusOr<std::span<const float>> read_block(uint32_t index, uint32_t* first);

  // Parameters and bits per part, from the chunk framing and stream lengths.
  StatusOr<BitReport> report() const;

 private:
  Impl() = default;
  // The public functions run these through no_throw() (status.h).
  static StatusOr<std::unique_ptr<Impl>> open_unguarded(std::unique_ptr<ByteSource> source,
                                                        const DecodeOptions& options);
  StatusOr<std::span<const float>> decode_gof_unguarded(uint32_t g);
  StatusOr<BitReport> report_unguarded() const;
  // `buffer`: storage to reuse (its capacity), or empty.
  StatusOr<std::vector<uint8_t>> read_gof_chunk(uint32_t g, std::vector<uint8_t> buffer = {}) const;
  Status prepare_labels(uint32_t g);
  Status prepare_first_frame(uint32_t g);

  // The pipeline (see the top): a GOF whose streams decode on pool_.
  struct Pending;
  StatusOr<std::span<const float>> decode_gof_pipelined(uint32_t g);
  std::shared_ptr<Pending> start_pending(uint32_t g, std::span<const uint8_t> labels_before,
                                         const std::shared_ptr<Pending>& previous);
  void submit_stream(const std::shared_ptr<Pending>& p, uint32_t k);
  // With pipeline_mutex_ held: queues the reconstruction of `p` on the pool
  // once every stream is decoded and frame 0 is known.
  void maybe_submit_reconstruction(const std::shared_ptr<Pending>& p, uint32_t running);
  // Inverse transform of a decoded GOF into `frames` (resized to frames + 1).
  void reconstruct(const Pending& p, HugeVector<float>& frames) const;
  void cancel_pipeline();

  std::unique_ptr<ByteSource> source_;
  DecodeOptions limits_;
  codec::FileHeader header_;
  Header public_header_;
  uint16_t version_ = 0;
  SequenceInfo info_;
  Connectivity connectivity_;
  uint64_t connectivity_bytes_ = 0;
  uint64_t permutation_bytes_ = 0;
  codec::FileTail tail_;  // where the chunks are
  codec::CodingGraph graph_;

  // State of the GOF decoded last.
  int64_t current_ = -1;
  HugeVector<float> frames_;        // (frames + 1) x 3V
  std::vector<uint8_t> labels_;     // labels in force for current_
  int64_t labels_for_ = -1;         // the GOF labels_ belongs to
  std::vector<float> first_frame_;  // frame 0 of GOF first_frame_for_
  int64_t first_frame_for_ = -1;

  std::mutex pipeline_mutex_;
  std::condition_variable pipeline_changed_;
  std::deque<std::shared_ptr<Pending>> pipeline_;  // consecutive GOFs, at most 2
  HugeVector<int32_t> spare_q_;                    // a done GOF's buffer, reused
  HugeVector<float> spare_frames_;                 // frames of a GOF handed out before, reused
  std::vector<uint8_t> spare_bytes_;               // a done GOF's chunk, reused (fresh pages cost faults)
  std::vector<std::unique_ptr<codec::SpatialScratch>> spare_scratch_;  // the jobs', reused
  bool pool_tried_ = false;
  std::unique_ptr<WorkerPool> pool_;  // last: stopped before the rest goes
};

}  // namespace meshseq
