#include "meshseq/connectivity/index_delta_coder.h"

#include "meshseq/core/byte_io.h"
#include "meshseq/entropy/integer_coder.h"

namespace meshseq::connectivity {

// Layout: varint triangle count, then a range-coded stream of 3 * T signed
// differences (each index minus the previous one, the first minus 0), one
// SIntModel per corner position.
std::vector<uint8_t> encode_index_delta(const Connectivity& c) {
  ByteWriter w;
  w.write_varint(c.triangles.size());
  entropy::RangeEncoder enc;
  entropy::SIntModel models[3];
  int64_t previous = 0;
  for (const Triangle& t : c.triangles) {
    for (int k = 0; k < 3; ++k) {
      models[k].encode(enc, static_cast<int32_t>(int64_t{t[k]} - previous));
      previous = t[k];
    }
  }
  w.write_bytes(enc.finish());
  return std::move(w.bytes());
}

StatusOr<Connectivity> decode_index_delta(std::span<const uint8_t> payload, uint32_t vertex_count,
                                          const DecodeLimits& limits) {
  ByteReader r(payload);
  uint64_t count = 0;
  if (!r.read_varint(&count)) return Truncated("connectivity: triangle count truncated");
  if (count > limits.max_triangles) {
    return LimitExceeded("connectivity: {} triangles exceed the decoder limit of {}", count, limits.max_triangles);
  }
  // Each triangle costs at least 3 zero flags; an adaptive coder can push
  // that near 0.001 bit each, so the byte count only bounds it loosely: 8192
  // triangles per byte is far beyond what the models can reach.
  if (count > (r.remaining() + 1) * 8192) {
    return Corrupt("connectivity: {} triangles cannot fit in {} bytes", count, r.remaining());
  }
  Connectivity c;
  c.vertex_count = vertex_count;
  c.triangles.resize(static_cast<size_t>(count));
  entropy::RangeDecoder dec(r.rest());
  entropy::SIntModel models[3];
  int64_t previous = 0;
  for (size_t f = 0; f < c.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int32_t delta = 0;
      if (!models[k].decode(dec, &delta)) return Corrupt("connectivity: face {} corrupt", f + 1);
      const int64_t v = previous + delta;
      if (v < 0 || v >= vertex_count) {
        return Corrupt("connectivity: face {} references vertex {} of {}", f + 1, v + 1, vertex_count);
      }
      c.triangles[f][k] = static_cast<uint32_t>(v);
      previous = v;
    }
    if (dec.overrun()) return Truncated("connectivity: truncated at face {}", f + 1);
  }
  if (!dec.finished_exactly()) return Corrupt("connectivity: trailing bytes after the last face");
  return c;
}

}  // namespace meshseq::connectivity
