// Bitstream of Method::kToumaGotsman, shared by tg_encoder.cpp and
// tg_decoder.cpp: header fields, flags, the adaptive contexts, and the
// binarization of every symbol (encoder and decoder of each side by side, so
// the two cannot drift apart). docs/CONNECTIVITY.md describes the layout.
#pragma once

#include <algorithm>
#include <cstdint>

#include "meshseq/connectivity/valence_model.h"
#include "meshseq/entropy/integer_coder.h"
#include "meshseq/entropy/range_coder.h"

namespace meshseq::connectivity::tg {

// Header flags.
inline constexpr uint32_t kHasDummies = 1;      // loop counts per component, dummy flags
inline constexpr uint32_t kHasCopies = 2;       // a copy flag per real vertex
inline constexpr uint32_t kHasPermutation = 4;  // a permutation stream follows
inline constexpr uint32_t kKnownFlags = kHasDummies | kHasCopies | kHasPermutation;

// Bounds the decoder applies to header counts against the bytes that carry
// them. A symbol can cost as little as ~4.4e-5 bit (the coder's probability
// floor); a face costs at least one such decision on average over a
// component (two faces per vertex, ~5 decisions per vertex), so 2^18 faces
// per byte is a safe ceiling: it rejects nonsense without rejecting any
// stream the encoder can make.
inline constexpr uint64_t kMaxFacesPerByte = uint64_t{1} << 18;

struct Models {
  entropy::BitModel choice_is_add;
  entropy::BitModel choice_is_split;
  ValenceModel valence;
  entropy::UIntModel loops;
  entropy::BitModel is_dummy;
  entropy::UIntModel dummy_valence;
  entropy::BitModel is_copy;
  entropy::UIntModel copy_distance;
  entropy::BitModel split_backward;
  entropy::UIntModel split_distance;
  entropy::UIntModel split_free;
  entropy::UIntModel merge_list;
  entropy::BitModel merge_backward;
  entropy::UIntModel merge_distance;
  entropy::UIntModel merge_free;
  entropy::SIntModel extra_index[3];
};

// The context of the second and third vertex of a component.
inline ValenceNeighbourhood start_neighbourhood(uint32_t a, uint32_t b, bool boundary) {
  ValenceNeighbourhood h;
  h.a = a;
  h.b = b;
  h.boundary = boundary;
  return h;
}

// --- valence of a dummy vertex (its boundary loop's length) --------------
inline void encode_dummy_valence(entropy::RangeEncoder& enc, Models& m, uint32_t valence) {
  m.dummy_valence.encode(enc, valence - 2);
}
inline bool decode_dummy_valence(entropy::RangeDecoder& dec, Models& m, uint32_t* valence) {
  uint32_t s = 0;
  if (!m.dummy_valence.decode(dec, &s) || s > UINT32_MAX - 2) return false;
  *valence = s + 2;
  return true;
}

// --- list offsets: the shorter way round ----------------------------------
// A split target is 2..size-1 elements forward of the focus, a merge target
// 0..size-1 forward of its list's focus; both are sent as a direction and a
// distance, so the decoder's walk is never longer than half the list.
inline void encode_offset(entropy::RangeEncoder& enc, entropy::BitModel& backward, entropy::UIntModel& distance,
                          uint32_t offset, uint32_t size, uint32_t min_offset) {
  const uint32_t back = size - offset;  // >= 1
  if (back < offset) {
    enc.encode(backward, 1);
    distance.encode(enc, back - 1);
  } else {
    enc.encode(backward, 0);
    distance.encode(enc, offset - min_offset);
  }
}
// False when the offset is outside min_offset..size-1.
inline bool decode_offset(entropy::RangeDecoder& dec, entropy::BitModel& backward, entropy::UIntModel& distance,
                          uint32_t size, uint32_t min_offset, uint32_t* offset) {
  const int back = dec.decode(backward);
  uint32_t d = 0;
  if (!distance.decode(dec, &d)) return false;
  uint64_t o;
  if (back) {
    if (uint64_t{d} + 1 > size) return false;
    o = size - (uint64_t{d} + 1);
  } else {
    o = uint64_t{d} + min_offset;
  }
  if (o < min_offset || o >= size) return false;
  *offset = static_cast<uint32_t>(o);
  return true;
}

}  // namespace meshseq::connectivity::tg
