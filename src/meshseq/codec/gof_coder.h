// One GOF chunk: what it holds, how it is serialized, and the
// reconstruction that encoder and decoder share.
//
// Payload of a 'G' chunk (docs/FORMAT.md):
//   varint gof index, varint first frame, varint frames, u8 flags
//     (bit 0: has look-ahead)
//   f32 steps: LF x y z, then HF level 1..L x y z
//   u8 cluster mode (0: one cluster, 1: labels of the previous GOF, 2: new
//     labels follow), f32 displacement step
//   streams, each varint length + range-coded bytes:
//     [labels, if mode 2] displacements, LF, HF level 1..L
//
// LF values a chunk holds: the LF frames of the GOF except its frame 0,
// which the previous chunk carries as its look-ahead (the first chunk holds
// its frame 0 too), and the look-ahead frame, uncompensated (it is frame 0
// of the next GOF). So a GOF decodes from its own chunk plus the last LF
// value of the previous one, and the encoder knows every value it predicts
// from when it codes a GOF.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/compensation.h"
#include "meshseq/codec/container.h"
#include "meshseq/codec/gof_layout.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/core/huge_pages.h"
#include "meshseq/core/status.h"

namespace meshseq::codec {

enum class ClusterMode : uint8_t { kSingle = 0, kPrevious = 1, kNew = 2 };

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

// Local frames whose LF values the chunk carries (see above).
std::vector<uint32_t> chunk_lf_frames(const GofLayout& layout, bool first_gof);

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
  // The error of the first stream that failed (LF, then HF by level).
  Status status() const;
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

// The largest quantizer or displacement step a chunk may hold (docs/FORMAT.md,
// "Decoder limits"). Quantized values are within +-2^28 steps and the
// synthesis of at most 10 lifting levels plus the displacement vectors
// multiplies magnitudes by less than 2^8: every reconstructed coordinate
// stays below 2^116, so a decoded frame is finite whatever the file says.
inline constexpr float kMaxStep = 0x1p80f;
// The coordinates the encoder takes (LimitExceeded beyond). Every subband of
// such input stays below 2^68 in magnitude, so a step of kMaxStep already
// quantizes it to zeros: the encoder clamps larger steps (an unreachable rate
// target) to kMaxStep without changing a value.
inline constexpr double kMaxCoordinate = 0x1p64;

// log2 of the units per step of the quantized values (0 paper, 4 default).
int value_shift(const FileHeader& header);
// A quantized value as a coordinate: float(q) * (step * 2^-shift).
inline float dequantize(int32_t q, float step, int shift) {
  return static_cast<float>(q) * (step * (1.0f / static_cast<float>(1 << shift)));
}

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
// Frame 0 on the chunk's LF grid (the reference of the first LF frame).
std::vector<int32_t> lf_reference(std::span<const float> first_frame, const std::array<float, 3>& step);

// The coding graph of a file. Order: the connectivity coder's traversal when
// the header says so (and the coder has one), else the vertex index order
// (paper profile) or breadth-first over the connectivity (default profile).
// The default profile adds the causal neighbours its spatial coder predicts
// from. `traversal`: Decoded::traversal_order of the decoded connectivity.
// A relative estimate of the work of coding stream k (0 = LF, j = HF level
// j) of `frames` frames, for ordering parallel tasks (core/parallel.h).
double stream_work_estimate(uint32_t stream, size_t frames);

CodingGraph coding_graph_for(const FileHeader& header, const Connectivity& connectivity,
                             std::span<const uint32_t> traversal);

// Reconstructs the GOF's frames into `out` ((frames + 1) x 3V floats):
// frames 0..frames-1 are the decoded positions; frame `frames` (with a
// look-ahead) the decoded first frame of the next GOF. `first_frame` is the
// decoded frame 0 (the previous chunk's look-ahead), empty for GOF 0.
void reconstruct_gof(const GofLayout& layout, const GofPayload& gof, int shift, std::span<const uint8_t> labels,
                     std::span<const float> first_frame, std::span<float> out);

// The layout of GOF `index` of a file.
GofLayout gof_layout_for(const FileHeader& header, uint32_t index);

}  // namespace meshseq::codec
