// What the bit allocation modelled and predicted for each subband, and the
// optional 'M' chunk that keeps it in the file (encode --keep-model) for
// `meshseq info`. Decoders skip the chunk (docs/FORMAT.md); only the report
// reads it.
//
// Payload of an 'M' chunk (docs/FORMAT.md, normative):
//   u8 layout version (1), u8 flags (bit 0: rate fits present),
//   u32 GOF count, u8 levels L
//   per GOF: u16 rate correction per level (LF, HF 1..L), then per subband
//     (LF x y z, HF level 1 x y z, ..., level L x y z):
//     u16 sigma, u8 shape x 100, [u16 rate sigma, u8 rate shape x 100],
//     u16 predicted bits
// u16 values are logarithmic: 0 is 0, k > 0 is 2^((k - 32768) / 512)
// (0.07 % resolution, 2^-64 to 2^64).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/core/status.h"
#include "meshseq/meshseq.h"

namespace meshseq::codec {

// Exact size of the 'M' chunk (framing included) for a file's GOFs.
uint64_t model_chunk_bytes(uint32_t gofs, uint32_t levels, bool rate_fits);

// `subbands`: (3 + 3L) per GOF, GOF after GOF, in the order above.
std::vector<uint8_t> serialize_model(std::span<const SubbandReport> subbands, uint32_t gofs, uint32_t levels,
                                     bool rate_fits);
// The subbands of a payload (steps left 0: they are in the 'G' chunks).
StatusOr<std::vector<SubbandReport>> parse_model(std::span<const uint8_t> payload, uint32_t gofs, uint32_t levels);

}  // namespace meshseq::codec
