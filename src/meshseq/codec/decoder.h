// The decoder: a .msq file as a FrameSource. Frames are decoded one GOF at
// a time; reading in order decodes each chunk once, a jump to frame k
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
// limits (DecoderLimits) and against the bytes that remain before anything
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

#include "meshseq/codec/codec.h"
#include "meshseq/codec/gof_coder.h"
#include "meshseq/core/parallel.h"

namespace meshseq::codec {

// What `info` shows of a .msq file (no entropy decoding needed).
struct FileReport {
  FileHeader header;
  uint16_t version = 0;
  uint64_t bytes = 0;
  PartBits bits;
  uint32_t connectivity_method = 0;
  struct Gof {
    uint32_t first_frame = 0, frames = 0;
    uint64_t bytes = 0;
    GofSteps steps;
    ClusterMode cluster_mode = ClusterMode::kSingle;
    uint64_t lf_bytes = 0;           // of the LF stream
    std::vector<uint64_t> hf_bytes;  // of each HF level's stream
  };
  std::vector<Gof> gofs;
  // The payload of the optional 'M' chunk (CRC checked; parse with
  // model_chunk.h), empty without one.
  std::vector<uint8_t> model;
};

class Decoder final : public FrameSource {
 public:
  ~Decoder() override;
  static StatusOr<std::unique_ptr<Decoder>> open(std::unique_ptr<ByteSource> source, const DecoderLimits& limits = {});
  static StatusOr<std::unique_ptr<Decoder>> open_file(const std::string& path, const DecoderLimits& limits = {});

  const SequenceInfo& info() const override { return info_; }
  const Connectivity* connectivity() const override { return &connectivity_; }
  // The vertex order and neighbourhoods the geometry is coded in (tools and fuzz seeds).
  const CodingGraph& coding_graph() const { return graph_; }
  Status read_frame(uint32_t index, std::span<float> xyz) override;
  // The frames of the GOF that holds frame `index` (decode_gof()).
  StatusOr<std::span<const float>> read_block(uint32_t index, uint32_t* first) override;

  const FileHeader& header() const { return header_; }
  uint32_t gof_count() const { return header_.gof_count(); }
  // Decodes GOF g (if it is not the current one) and returns its frames
  // (frames x 3V floats).
  StatusOr<std::span<const float>> decode_gof(uint32_t g);

  // Parameters and bits per part, from the chunk framing and stream lengths.
  StatusOr<FileReport> report() const;

 private:
  Decoder() = default;
  // The public functions run these through no_throw() (status.h).
  static StatusOr<std::unique_ptr<Decoder>> open_unguarded(std::unique_ptr<ByteSource> source,
                                                           const DecoderLimits& limits);
  StatusOr<std::span<const float>> decode_gof_unguarded(uint32_t g);
  StatusOr<FileReport> report_unguarded() const;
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
  DecoderLimits limits_;
  FileHeader header_;
  uint16_t version_ = 0;
  SequenceInfo info_;
  Connectivity connectivity_;
  uint32_t connectivity_method_ = 0;
  uint64_t connectivity_bytes_ = 0;
  uint64_t permutation_bytes_ = 0;
  std::vector<uint64_t> gof_offsets_;
  uint64_t index_offset_ = 0;
  uint64_t model_offset_ = 0;  // of the optional 'M' chunk, 0 without one
  CodingGraph graph_;

  // State of the GOF decoded last.
  int64_t current_ = -1;
  HugeVector<float> frames_;        // (frames + 1) x 3V
  std::vector<uint8_t> labels_;     // labels in force for current_
  int64_t labels_for_ = -1;         // the GOF labels_ belongs to
  std::vector<float> first_frame_;  // frame 0 of GOF first_frame_for_
  int64_t first_frame_for_ = -1;

  std::mutex pipeline_mutex_;
  std::condition_variable pipeline_changed_;
  std::deque<std::shared_ptr<Pending>> pipeline_;               // consecutive GOFs, at most 2
  HugeVector<int32_t> spare_q_;                                 // a done GOF's buffer, reused
  HugeVector<float> spare_frames_;                              // frames of a GOF handed out before, reused
  std::vector<uint8_t> spare_bytes_;                            // a done GOF's chunk, reused (fresh pages cost faults)
  std::vector<std::unique_ptr<SpatialScratch>> spare_scratch_;  // the jobs', reused
  bool pool_tried_ = false;
  std::unique_ptr<WorkerPool> pool_;  // last: stopped before the rest goes
};

}  // namespace meshseq::codec
