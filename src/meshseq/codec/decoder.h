// The decoder behind the public meshseq::Decoder (meshseq/meshseq.h): a .msq
// file opened (format/container.h checks its framing, the connectivity is
// decoded and the coding graph built), then decoded one GOF at a time.
// Reading in order decodes each chunk once, ahead on worker threads where
// there are some (decode_pipeline.h); a jump to frame k first decodes what
// its GOF depends on: the cluster labels in force and its frame 0 (the last
// LF value of the previous chunk, which in the default profile needs the
// chain of LF streams before it).
//
// Safe for untrusted input: every count is checked against the documented
// limits (DecodeOptions) and against the bytes that remain before anything
// is allocated; every chunk's CRC is verified before it is parsed; every
// failure is a Status naming the file and the byte offset or GOF. No
// exception leaves it: memory that cannot be had within those limits is a
// kOutOfMemory Status.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "meshseq/codec/decode_pipeline.h"
#include "meshseq/codec/window_decoder.h"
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
  const codec::CodingGraph& coding_graph() const { return file_.graph; }
  const codec::FileHeader& file_header() const { return file_.header; }
  const Header& header() const { return public_header_; }
  uint32_t gof_count() const { return file_.header.gof_count(); }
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
  // The KLT files' decoder, made on first use.
  codec::WindowDecoder& window_decoder();
  // A decode that ran out of memory midway leaves nothing decoded trusted.
  template <typename T>
  T forget_after_out_of_memory(T result);
  StatusOr<BitReport> report_unguarded() const;
  // What GOF g depends on, decoded from the chunks before it.
  Status prepare(uint32_t g);
  Status prepare_labels(uint32_t g);
  Status prepare_first_frame(uint32_t g);

  std::unique_ptr<ByteSource> source_;
  DecodeOptions limits_;
  codec::CodedFile file_;  // header, chunk offsets, coding graph
  Header public_header_;
  SequenceInfo info_;
  Connectivity connectivity_;
  uint64_t connectivity_bytes_ = 0;
  uint64_t permutation_bytes_ = 0;

  // State of the GOF decoded last.
  int64_t current_ = -1;
  HugeVector<float> frames_;        // (frames + 1) x 3V
  std::vector<uint8_t> labels_;     // labels in force for labels_for_
  int64_t labels_for_ = -1;         // the GOF labels_ belongs to
  std::vector<float> first_frame_;  // frame 0 of GOF first_frame_for_
  int64_t first_frame_for_ = -1;

  bool pipeline_tried_ = false;
  std::unique_ptr<codec::DecodePipeline> pipeline_;  // lifting files; stopped before the rest goes
  std::unique_ptr<codec::WindowDecoder> windows_;    // KLT files; the same
};

}  // namespace meshseq
