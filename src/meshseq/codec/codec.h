// The meshseq codec: encode a frame source into a .msq file, and decode a
// .msq file as a frame source. This is the library's entry point for both.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "meshseq/codec/container.h"
#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/core/file.h"
#include "meshseq/core/sequence.h"

namespace meshseq::codec {

// Bits spent on each part of a file (DESIGN.md, `info --json` "bits").
struct PartBits {
  uint64_t header = 0;        // preamble, header, chunk framing, steps, index, trailer
  uint64_t connectivity = 0;  // connectivity symbols
  uint64_t permutation = 0;   // restoring the input vertex order
  uint64_t compensation = 0;  // cluster labels and displacement vectors
  uint64_t lf = 0;
  std::vector<uint64_t> hf;  // per level, finest (1) first
  uint64_t model = 0;        // the optional 'M' chunk (encode --keep-model), framing included
  uint64_t total() const {
    uint64_t t = header + connectivity + permutation + compensation + lf + model;
    for (uint64_t b : hf) t += b;
    return t;
  }
};

}  // namespace meshseq::codec
