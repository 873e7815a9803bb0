// The embedded default animation: a tube that bends, twists and breathes,
// generated here so that the repository needs no data files. It is what the
// set-up command encodes, decodes and evaluates, and a realistic small input
// for tests (smooth motion, open boundaries at both ends).
#pragma once

#include <cstdint>

#include "meshseq/core/sequence.h"

namespace meshseq {

struct SampleOptions {
  uint32_t around = 48;  // vertices around the tube
  uint32_t along = 64;   // rings along it
  uint32_t frames = 100;
  double frame_rate = 25.0;
};

Sequence make_sample_animation(const SampleOptions& options = {});

}  // namespace meshseq
