// One GOF through the encoder's stages: geometry compensation, the temporal
// transform, the statistics the bit allocation needs (prepare(), problem()),
// then for given steps quantization, the coded chunk and the reconstruction
// the decoder will compute (code()).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/format/container.h"
#include "meshseq/codec/gof_coder.h"
#include "meshseq/codec/rate/allocation.h"

namespace meshseq::codec {

// Encoder state carried from one GOF to the next.
struct Carry {
  std::vector<float> original;       // frame 0 of the next GOF, as read
  std::vector<float> reconstructed;  // and as the decoder will have it
  std::vector<uint8_t> labels;       // cluster labels in force
};

// A GOF coded with given steps.
struct CodedGof {
  GofPayload payload;          // its steps as coded (quantize() may bound them)
  std::vector<uint8_t> chunk;  // the framed 'G' chunk
  HugeVector<float> recon;     // what the decoder reconstructs, (frames + 1) x 3V
  double error = 0.0;          // squared error of its frames against the originals
  double bits() const { return 8.0 * static_cast<double>(chunk.size()); }
};

class GofEncoder {
 public:
  // `threads`: for the work inside a GOF (run_all()).
  GofEncoder(const FileHeader& header, const Connectivity& connectivity, std::span<const uint32_t> traversal,
             double quality, unsigned threads);

  // frames: (layout.frames + 1) x 3V originals (frame 0 and the look-ahead
  // included). Compensates them in place, keeps the transform of the
  // compensated GOF, and returns the payload without steps or values.
  GofPayload prepare(uint32_t index, const GofLayout& layout, HugeVector<float>& frames, Carry& carry);

  // The allocation problem of the prepared GOF (statistics of its subbands).
  AllocationProblem problem(const GofPayload& g, const GofLayout& layout, const Carry& carry) const;

  // Bits of the chunk that do not depend on the steps (framing, steps,
  // labels, displacement vectors).
  double side_bits(const GofPayload& g, const GofLayout& layout) const;

  // One step for every subband: bbox diagonal * 2^-quality.
  GofSteps uniform_steps() const;

  // The prepared GOF `prepared` quantized with `steps`, coded, and
  // reconstructed as the decoder will; `originals`: its frames as read.
  CodedGof code(const GofPayload& prepared, const GofSteps& steps, const GofLayout& layout, const Carry& carry,
                std::span<const float> originals) const;

 private:
  // Quantizes with g.steps: each subband on its own (paper), or by spatial
  // DPCM (default profile; spatial_quantizer.h), which needs the decoded
  // frame 0 of the GOF as the LF reference (empty for GOF 0). Steps too fine
  // for the decoder's value range, or not positive numbers, are bounded
  // first (bound_steps()), so g.steps may change.
  void quantize(GofPayload& g, const GofLayout& layout, const Carry& carry) const;
  void reconstruct(const GofPayload& g, const GofLayout& layout, const Carry& carry, HugeVector<float>& recon) const;
  std::span<const uint8_t> labels(const GofPayload& g, const Carry& carry) const;
  void bound_steps(GofPayload& g, const GofLayout& layout, const Carry& carry) const;
  void add_prediction_fits(AllocationProblem& p, const GofPayload& g, const GofLayout& layout,
                           const Carry& carry) const;
  void compensate(GofPayload& g, const GofLayout& layout, HugeVector<float>& frames, uint32_t total, Carry& carry);
  void quantize_frame(GofPayload& g, std::span<const float> values, uint32_t t, const std::array<float, 3>& step) const;
  std::span<const float> frame(const HugeVector<float>& frames, uint32_t t) const;
  void quantize_lf(GofPayload& g, const GofLayout& layout, const Carry& carry) const;

  const FileHeader& h_;
  double quality_;
  unsigned threads_;
  size_t stride_;
  CodingGraph graph_;
  HugeVector<float> coefficients_;  // the transform of the compensated GOF
};

}  // namespace meshseq::codec
