// A GOF's entropy-coded streams, both sides: what a GOF holds once
// quantized (GofPayload), coded into a 'G' chunk's payload
// (format/gof_chunk.h frames it), and decoded back, in one call or stream by
// stream for a caller that schedules the streams itself (the decoder's
// pipeline). The streams: the compensation's labels and displacement vectors
// (compensation.h), the LF values and each HF level's coefficients, coded by
// the profile's coder (paper_coefficient_coder.h or spatial_coder.h).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/compensation.h"
#include "meshseq/codec/format/container.h"
#include "meshseq/codec/format/gof_chunk.h"
#include "meshseq/codec/gof_layout.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/core/huge_pages.h"
#include "meshseq/core/status.h"

namespace meshseq::codec {

struct GofPayload {
  uint32_t index = 0;
  uint32_t first_frame = 0;
  uint32_t frames = 0;
  bool has_lookahead = false;
  GofSteps steps;
  ClusterMode cluster_mode = ClusterMode::kSingle;
  std::vector<uint8_t> labels;  // with kNew
  Displacements displacements;  // frames + look-ahead entries
  // Quantized values, (frames + 1) x 3V, frame-major; HF frames hold HF
  // coefficients, LF frames LF values; entries the chunk does not carry are 0.
  // In units of step / 2^value_shift(header) (the default profile's spatial
  // DPCM keeps 1/16 step; the paper's coder whole steps).
  HugeVector<int32_t> q;
  // Default profile: the spatial predictor of each coded frame and axis, by
  // local frame.
  std::vector<Predictors> predictors;

  // Sizes of the streams (for the bit accounting of `info`).
  size_t label_bytes = 0, displacement_bytes = 0, lf_bytes = 0;
  std::vector<size_t> hf_bytes;
};

// `graph`: the coding order (and, for the default profile, the neighbours
// the spatial coder predicts from); see coding_graph_for().
// `first_frame`: the decoded frame 0 of the GOF (empty for GOF 0), which the
// default profile's LF prediction refers to.
// `threads`: for the streams, coded at once (run_all()).
std::vector<uint8_t> encode_gof_payload(GofPayload& gof, const GofLayout& layout, const FileHeader& header,
                                        const CodingGraph& graph, std::span<const float> first_frame, unsigned threads);

// How much of a chunk to entropy-decode; every stream's length is always
// read and checked (so `info` can count bits without decoding).
enum class DecodeDepth { kFraming, kLabels, kLowFrequency, kAll };

// `previous_labels`: labels in force before this GOF (for kPrevious; may be
// empty below DecodeDepth::kAll).
// `threads`: for the streams, decoded at once (run_all()).
StatusOr<GofPayload> decode_gof_payload(std::span<const uint8_t> bytes, const FileHeader& header,
                                        uint32_t expected_index, std::span<const uint8_t> previous_labels,
                                        const CodingGraph& graph, std::span<const float> first_frame,
                                        DecodeDepth depth = DecodeDepth::kAll, unsigned threads = 0);

// decode_gof_payload() in parts, for a caller that runs the entropy-coded
// streams where it wants (the decoder's pipeline): start_gof_decoding()
// parses the chunk and decodes its labels and displacement vectors; then
// set_first_frame() (which the LF stream of the default profile predicts
// from) and decode(k) for every stream k, at once on distinct threads if
// wanted, and status(). The spans point into the chunk's bytes, which must
// outlive the object; the object must not move once streams are decoding.
struct GofDecoding {
  GofPayload payload;
  GofLayout layout;
  bool spatial = false;
  std::vector<std::span<const uint8_t>> streams;  // LF, HF 1..L (as deep as asked)
  std::vector<std::vector<SpatialFrame>> frames;  // per stream, spatial coder
  std::vector<int32_t> reference;                 // frame 0 on the LF grid
  std::vector<uint8_t> ok;                        // per stream, after decode(k)

  // `first_frame`: as for decode_gof_payload(); before decode(0).
  void set_first_frame(std::span<const float> first_frame);
  // A relative estimate of decode(k)'s work (core/parallel.h's costs).
  double cost(uint32_t k, uint32_t vertex_count) const;
  bool decode(uint32_t k, const CodingGraph& graph, SpatialScratch* scratch = nullptr);
  // Whether every stream decoded.
  bool decoded() const;
  // The error of the first stream that failed (LF, then HF by level), with
  // where and why (the stream is decoded again to find out).
  Status status(const CodingGraph& graph);

 private:
  StreamFault diagnose(uint32_t k, const CodingGraph& graph);
};
// `storage`: a buffer for payload.q whose capacity is reused (from an
// earlier GOF), or empty.
StatusOr<std::unique_ptr<GofDecoding>> start_gof_decoding(std::span<const uint8_t> bytes, const FileHeader& header,
                                                          uint32_t expected_index,
                                                          std::span<const uint8_t> previous_labels,
                                                          const CodingGraph& graph, DecodeDepth depth,
                                                          HugeVector<int32_t> storage = {});

// Whether a chunk's LF stream refers to frame 0 of its GOF (so decoding it
// needs the chunks before).
bool lf_refers_to_first_frame(const FileHeader& header);

// The spatial coder's frames of a chunk: its LF frames (the first refers to
// `reference`, frame 0 on the chunk's LF grid, when not empty), and the HF
// frames of each level. `input`: the encoder's values to quantize, by local
// frame (the look-ahead's may differ from the GOF buffer: pass it apart), or
// null in the decoder.
std::vector<SpatialFrame> lf_spatial_frames(GofPayload& g, const GofLayout& layout, size_t stride,
                                            std::span<const int32_t> reference, const float* input,
                                            const float* lookahead_input);
std::vector<SpatialFrame> hf_spatial_frames(GofPayload& g, const GofLayout& layout, uint32_t level, size_t stride,
                                            const float* input);
// " at frame F, vertex V, x: why" for a fault (`frame`: its frame number in
// the sequence, -1 none).
std::string fault_place(const StreamFault& f, int64_t frame);

// A relative estimate of the work of coding stream k (0 = LF, j = HF level
// j) of `frames` frames, for ordering parallel tasks (core/parallel.h).
double stream_work_estimate(uint32_t stream, size_t frames);

}  // namespace meshseq::codec
