// Where each frame of a GOF goes in the scan-based (2,0) lifting transform
// (paper sections 2 and 3.2).
//
// Lifting (2,0) is predict-only: at level j (step s = 2^(j-1)) every frame at
// an odd multiple of s becomes a high-frequency (HF) coefficient frame
//     H[t] = x[t] - (x[t - s] + x[t + s]) / 2
// and the frames at multiples of 2^L are the low-frequency (LF) subband.
// The right neighbour of the last frame of a GOF is the first frame of the
// next GOF (the look-ahead frame), so a GOF whose length is a multiple of
// 2^L is transformed exactly as the whole sequence would be. At the end of
// the sequence the signal is extended symmetrically: the missing right
// neighbour of an odd sample is the next-to-last sample of that level, i.e.
// t - s.
//
// The default profile may predict with four taps instead (Deslauriers-Dubuc
// cubic interpolation, H[t] = x[t] - (9 (x[t-s] + x[t+s]) - x[t-3s] - x[t+3s])
// / 16) wherever all four frames lie in the GOF and its look-ahead; elsewhere
// it keeps the two-tap rule. Smooth motion leaves far smaller coefficients
// (docs/DECISIONS.md, "Four-tap temporal prediction").
#pragma once

#include <cstdint>
#include <vector>

#include "meshseq/codec/format/container.h"

namespace meshseq::codec {

struct HfFrame {
  uint32_t t;              // local frame index, odd multiple of 2^(level-1)
  uint32_t left;           // t - s
  uint32_t right;          // t + s, the look-ahead frame, or t - s at the sequence end
  bool cubic = false;      // four-tap prediction
  uint32_t far_left = 0;   // t - 3s (cubic only)
  uint32_t far_right = 0;  // t + 3s (cubic only)
};

struct GofLayout {
  uint32_t frames = 0;         // frames of this GOF (local 0..frames-1)
  bool has_lookahead = false;  // frame `frames` exists as a predictor
  uint32_t levels = 0;
  // LF positions inside the GOF (multiples of 2^levels, < frames).
  std::vector<uint32_t> lf;
  // hf[j - 1] = HF frames of level j, in increasing t.
  std::vector<std::vector<HfFrame>> hf;

  // Level of local frame t: 0 for LF, j >= 1 for HF of level j.
  uint32_t level_of(uint32_t t) const;
};

// `frames` >= 1. With a look-ahead, frames must be a multiple of 2^levels.
GofLayout make_gof_layout(uint32_t frames, uint32_t levels, bool has_lookahead, bool cubic = false);

// The layout of GOF `index` of a file.
GofLayout gof_layout_for(const FileHeader& header, uint32_t index);

// The local frames whose LF values a GOF's chunk carries: the LF frames of
// the GOF except frame 0, which the previous chunk carries as its look-ahead
// (the first chunk carries its frame 0 too), and the look-ahead frame,
// uncompensated (it is frame 0 of the next GOF). So a GOF decodes from its
// own chunk plus the last LF value of the previous one, and the encoder knows
// every value it predicts from when it codes a GOF.
std::vector<uint32_t> chunk_lf_frames(const GofLayout& layout, bool first_gof);

}  // namespace meshseq::codec
