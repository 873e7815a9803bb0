// The encoder: reads frames in order from a FrameSource, one GOF (plus its
// look-ahead frame) at a time, and writes the .msq container as it goes, so
// memory depends on the GOF size, not on the length of the sequence.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "meshseq/codec/codec.h"
#include "meshseq/codec/compensation.h"
#include "meshseq/codec/gof_coder.h"
#include "meshseq/codec/model_chunk.h"
#include "meshseq/metrics/metrics.h"

namespace meshseq::codec {

struct EncoderOptions {
  Profile profile = Profile::kDefault;
  uint32_t gof = 32;  // frames per GOF; 0 = the whole sequence as one GOF
  uint32_t levels = 4;
  // Displacement clusters; unset: 4 for --profile paper (its N = 4 case), 1
  // for the default profile, whose spatial prediction suffers from the
  // clusters' boundaries (measured 5-10 % more bits with 4, docs/DECISIONS.md).
  std::optional<uint32_t> clusters;
  bool compensation = true;
  // How the look-ahead frame's vector is sent (compensation.h); unset:
  // kLastFrame, eq. 2/4 of the paper, which also measured best.
  std::optional<LookaheadReference> lookahead;
  // Rate control, one of three modes:
  //   target_bpvf: model-based allocation for a rate in bits per vertex per
  //     frame, every byte of the file counted;
  //   target_kg: model-based allocation for a KG error in percent;
  //   neither: one uniform step for every subband, bbox diagonal * 2^-quality.
  std::optional<double> target_bpvf;
  std::optional<double> target_kg;
  double quality = 10.0;
  // Coding choices for experiments and benchmarks. two_pass: the rate
  // control of enc_rate_control.h (default: on except for --profile paper).
  std::optional<bool> two_pass;
  // Four-tap temporal prediction (gof_layout.h); default: on except for
  // --profile paper.
  std::optional<bool> cubic;
  // Code the vertices in the connectivity traversal's order (default: on
  // except for --profile paper, which codes the paper's index order).
  std::optional<bool> traversal_order;
  connectivity::EncodeOptions connectivity;
  // Keep the allocation's model (per subband: GGD parameters, predicted
  // bits) in an 'M' chunk for `meshseq info` (model_chunk.h; decoders skip
  // it). Only with target_bpvf or target_kg (without them there is no
  // model); its bytes count in the --bpvf budget.
  bool keep_model = false;
  // Called after each GOF with the number of frames done.
  std::function<void(uint32_t done, uint32_t total)> progress;
};

struct EncodeResult {
  FileHeader header;
  uint64_t bytes = 0;
  PartBits bits;
  ErrorMetrics error;  // of the reconstruction (equal to the decoder's output)
  double seconds = 0.0;
  // The model of every subband of every GOF ((3 + 3L) per GOF, model_chunk.h
  // order), with --bpvf / --kg; empty with --quality (one step, no model).
  std::vector<SubbandReport> subbands;
  // The steps coded in each GOF (every mode).
  std::vector<GofSteps> gof_steps;
  // Actual bits per GOF and level (0 = LF): the lengths of the coefficient
  // streams, which code x, y and z together (so there is no per-axis figure).
  std::vector<std::vector<uint64_t>> actual_bits;
  uint32_t attempts = 0;  // GOF encodings, retries included
  double bpvf() const {
    return 8.0 * static_cast<double>(bytes) / (static_cast<double>(header.vertex_count) * header.frame_count);
  }
};

// Where encoded bytes go: a file (atomically) or memory.
class ByteSink {
 public:
  virtual ~ByteSink() = default;
  virtual Status write(std::span<const uint8_t> bytes) = 0;
};

// Encodes `source` into `out`. When `reconstruction` is given, the decoded
// frames (bit-identical to what decoding the output gives) are written to it
// in order and it is finished.
StatusOr<EncodeResult> encode(FrameSource& source, ByteSink& out, const EncoderOptions& options,
                              FrameSink* reconstruction = nullptr);

// Encodes into a file, written to a temporary file and renamed at the end.
StatusOr<EncodeResult> encode_file(FrameSource& source, const std::string& path, bool overwrite,
                                   const EncoderOptions& options, FrameSink* reconstruction = nullptr);

// Encodes into memory.
StatusOr<EncodeResult> encode_memory(FrameSource& source, std::vector<uint8_t>* bytes, const EncoderOptions& options,
                                     FrameSink* reconstruction = nullptr);

Status validate_options(const EncoderOptions& options);

}  // namespace meshseq::codec
