// Decoder side of the connectivity coders: dispatch on the method byte.
#include "meshseq/connectivity/connectivity_coder.h"

#include "meshseq/connectivity/index_delta_coder.h"
#include "meshseq/connectivity/tg_coder.h"

namespace meshseq::connectivity {

namespace {

StatusOr<Decoded> decode_unguarded(std::span<const uint8_t> bytes, uint32_t vertex_count, const DecodeLimits& limits) {
  if (bytes.empty()) return Truncated("connectivity: empty");
  if (vertex_count > limits.max_vertices) {
    return LimitExceeded("connectivity: {} vertices exceed the decoder limit of {}", vertex_count, limits.max_vertices);
  }
  Decoded out;
  switch (bytes[0]) {
    case static_cast<uint8_t>(Method::kIndexDelta): {
      MESHSEQ_ASSIGN_OR_RETURN(out.connectivity, decode_index_delta(bytes.subspan(1), vertex_count, limits));
      return out;
    }
    case static_cast<uint8_t>(Method::kToumaGotsman):
      return decode_touma_gotsman(bytes.subspan(1), vertex_count, limits);
    default:
      return Unsupported("connectivity: unknown method {}", bytes[0]);
  }
}

}  // namespace

StatusOr<Decoded> decode(std::span<const uint8_t> bytes, uint32_t vertex_count, const DecodeLimits& limits) {
  return no_throw("connectivity", [&] { return decode_unguarded(bytes, vertex_count, limits); });
}

}  // namespace meshseq::connectivity
