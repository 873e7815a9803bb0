#include "meshseq/codec/gof_layout.h"

#include <cassert>

namespace meshseq::codec {

GofLayout make_gof_layout(uint32_t frames, uint32_t levels, bool has_lookahead, bool cubic) {
  assert(frames >= 1);
  assert(!has_lookahead || frames % (1u << levels) == 0);
  GofLayout g;
  g.frames = frames;
  g.has_lookahead = has_lookahead;
  g.levels = levels;
  const uint32_t lf_step = 1u << levels;
  for (uint32_t t = 0; t < frames; t += lf_step) g.lf.push_back(t);
  g.hf.resize(levels);
  for (uint32_t j = 1; j <= levels; ++j) {
    const uint32_t s = 1u << (j - 1);
    for (uint32_t t = s; t < frames; t += 2 * s) {
      uint32_t right = t + s;
      if (right > frames || (right == frames && !has_lookahead)) right = t - s;
      HfFrame f{t, t - s, right};
      const uint32_t last = has_lookahead ? frames : frames - 1;  // the last frame that exists
      if (cubic && t >= 3 * s && t + 3 * s <= last) {
        f.cubic = true;
        f.far_left = t - 3 * s;
        f.far_right = t + 3 * s;
      }
      g.hf[j - 1].push_back(f);
    }
  }
  return g;
}

uint32_t GofLayout::level_of(uint32_t t) const {
  if (t % (1u << levels) == 0) return 0;
  uint32_t j = 1;
  while ((t >> (j - 1) & 1u) == 0) ++j;
  return j;
}

GofLayout gof_layout_for(const FileHeader& header, uint32_t index) {
  return make_gof_layout(header.gof_frames(index), header.levels, header.gof_has_lookahead(index), header.cubic);
}

std::vector<uint32_t> chunk_lf_frames(const GofLayout& layout, bool first_gof) {
  std::vector<uint32_t> out;
  for (uint32_t t : layout.lf) {
    if (t != 0 || first_gof) out.push_back(t);
  }
  if (layout.has_lookahead) out.push_back(layout.frames);
  return out;
}

}  // namespace meshseq::codec
