// The default profile's data-adaptive temporal transform (format version 3):
// a trajectory KLT per window of frames, both sides (the encoder's analysis
// and choices are klt_encoder.h's).
//
// A window of n frames is V trajectories of 3n values, vertex v's
// y_v = (x_v(0..n-1), y_v(0..n-1), z_v(0..n-1)). The encoder sends K basis
// vectors b_k of length 3n (principal components of the y_v, not centred:
// the first carries the mean) and per component k a coefficient field c_k
// over the vertices; the decoder synthesizes
//   x(t, v, a) = sum_k B[a n + t][k] c_k(v),  k = 0, 1, ..., K - 1,
// in float, in that order, so encoder, decoder and WASM agree bit for bit.
//
// Streams of a window ('G' chunk, format/window_chunk.h):
//   basis: per component its step exponent e_k (the step is 2^(e_k / 8),
//     coded as the difference to the previous component's), its prediction
//     order along time (0, 1 or 2, restarting at each axis's segment of n
//     entries) and the 3n integer residuals, each with a context on the
//     previous residual's magnitude;
//   coefficients: the fields as frames of the spatial coder (spatial_coder.h,
//     its predictors and contexts unchanged), components 3m, 3m + 1, 3m + 2
//     as x, y, z of frame m, all with the window's one step; frames
//     0..first_stream-1 in the first stream (LF mode), the rest in the
//     second (HF mode), so that two threads decode a window (the encoder
//     chooses the split that balances their work: klt_encoder.cpp).
// docs/DECISIONS.md ("Temporal transform: lifting or trajectory KLT") has
// the measurements behind each choice.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "meshseq/codec/coding_graph.h"
#include "meshseq/codec/format/container.h"
#include "meshseq/codec/format/window_chunk.h"
#include "meshseq/codec/spatial_coder.h"
#include "meshseq/codec/stream_fault.h"
#include "meshseq/core/huge_pages.h"
#include "meshseq/core/status.h"

namespace meshseq::codec {

// Basis step exponents (steps 2^(e/8)) and quantized basis entries.
inline constexpr int32_t kMaxBasisExponent = 1000;
// (Order-2 residuals of such entries stay within int32.)
inline constexpr int32_t kMaxBasisValue = int32_t{1} << 28;

// 2^(exponent / 8), exactly the same float everywhere (no libm).
float basis_step(int32_t exponent);

// A window's basis as coded: per component its step exponent, prediction
// order and 3n quantized entries (component-major).
struct QuantizedBasis {
  uint32_t rows = 0;  // 3n
  uint32_t components = 0;
  std::vector<int32_t> exponents;
  std::vector<uint8_t> orders;
  std::vector<int32_t> values;  // components x rows

  // The dequantized basis, rows x components, row-major (the synthesis's).
  std::vector<float> dequantized() const;
};

// The prediction order (0, 1, 2) that costs component k least.
uint8_t best_basis_order(std::span<const int32_t> values, uint32_t segment);
std::vector<uint8_t> encode_basis(const QuantizedBasis& basis);
// `basis` has rows and components set; false (and `fault`) on corrupt data.
bool decode_basis(std::span<const uint8_t> bytes, QuantizedBasis* basis, StreamFault* fault);

// Decoded coefficient values (1/16 step, vertex layout, 3 per vertex) of
// frames [first, last), as the spatial coder's frames; `input` and the step
// are the encoder's.
std::vector<SpatialFrame> coefficient_spatial_frames(std::span<int32_t> values, std::vector<Predictors>& predictors,
                                                     uint32_t first, uint32_t last, uint32_t vertices,
                                                     const float* input, float step);

// Coefficient fields from the decoded values of coefficient frames
// [first, last) (`values` holds those frames only): component 3m + a < K of
// frame m into row 3m + a of `out`, rows `stride` >= V apart, the padding
// beyond V zero.
void dequantize_coefficients(std::span<const int32_t> values, uint32_t first, uint32_t last, uint32_t components,
                             uint32_t vertices, float step, float* out, size_t stride);

// Vertices per tile of the synthesis: a tile's accumulators (x, y and z of
// one frame) stay in registers while the basis rows run over the components.
inline constexpr uint32_t kSynthesisTile = 16;

// out = frames [first, last) of B C (frame-major, (last - first) x 3V),
// vertices [vertex_begin, vertex_end) only. B is rows x K (rows = 3n),
// C is K x V with rows `stride` >= V apart.
void synthesize_frames(const float* basis, const float* coefficients, size_t stride, uint32_t n, uint32_t components,
                       uint32_t vertices, uint32_t first, uint32_t last, uint32_t vertex_begin, uint32_t vertex_end,
                       float* out);
// Part i of `parts` of the vertices [0, vertices), in whole tiles: what
// threads synthesize apart.
std::pair<uint32_t, uint32_t> synthesis_part(uint32_t vertices, uint32_t i, uint32_t parts);
// Parts worth making of `vertices` for `wanted` threads (at most one per tile).
uint32_t synthesis_parts(uint32_t vertices, uint32_t wanted);
// All vertices, on up to `threads` threads (0: one per core).
void synthesize_frames(const float* basis, const float* coefficients, size_t stride, uint32_t n, uint32_t components,
                       uint32_t vertices, uint32_t first, uint32_t last, float* out, unsigned threads);

// A window's streams decoded: what any of its frames is made from.
struct WindowFields {
  uint32_t window = 0;
  uint32_t frames = 0;  // n
  uint32_t components = 0;
  uint32_t vertices = 0;
  size_t stride = 0;               // of a coefficient field: vertices rounded up to a tile
  std::vector<float> basis;        // 3n x K, row-major
  HugeBuffer<float> coefficients;  // K x stride, the padding zero

  // Frames [first, last) of the window, vertices [vertex_begin,
  // vertex_end), into `out` ((last - first) x 3V floats).
  void synthesize(uint32_t first, uint32_t last, uint32_t vertex_begin, uint32_t vertex_end, float* out) const {
    synthesize_frames(basis.data(), coefficients.data(), stride, frames, components, vertices, first, last,
                      vertex_begin, vertex_end, out);
  }
};

// Decoding window g's chunk into its fields, in kParts independent parts
// (the two coefficient streams, then the basis: the costliest first, so
// that two threads taking them in order finish together) that threads may
// share: start()
// checks the framing and allocates, run_part() decodes (each part once, any
// thread, concurrently), finish() after every part gives the first failure
// (the stream, coefficient frame, vertex and axis it was noticed at) or
// leaves `fields` complete.
class WindowFieldsDecoding {
 public:
  static constexpr uint32_t kParts = 3;
  static constexpr uint32_t kBasisPart = 2;  // parts 0 and 1: coefficient streams 1 and 2
  // `context` prefixes the error messages ("file: GOF g (offset o)").
  static StatusOr<std::unique_ptr<WindowFieldsDecoding>> start(std::vector<uint8_t> payload, const FileHeader& header,
                                                               uint32_t g, const CodingGraph& graph,
                                                               std::string context);
  void run_part(uint32_t part);
  Status finish();

  WindowFields fields;

 private:
  WindowFieldsDecoding() = default;
  std::vector<uint8_t> payload_;
  WindowChunk chunk_;
  const CodingGraph* graph_ = nullptr;
  std::string context_;
  // Coefficient frames [first, last) of stream `part` (1 or 2).
  std::pair<uint32_t, uint32_t> stream_frames(uint32_t part) const;

  QuantizedBasis basis_;
  StreamFault basis_fault_;
  std::array<bool, kParts> ok_ = {true, true, true};
};

// What the report shows of a window (parse_window_chunk(): no entropy
// decoding); `chunk_bytes`: the chunk's size, framing included.
GofReport window_report(const WindowChunk& w, uint64_t chunk_bytes);

}  // namespace meshseq::codec
