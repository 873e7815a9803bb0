#include "meshseq/codec/format/model_chunk.h"

#include <algorithm>
#include <cmath>

#include "meshseq/codec/format/container.h"
#include "meshseq/core/byte_io.h"

namespace meshseq::codec {
namespace {

constexpr uint8_t kLayoutVersion = 1;
constexpr double kLogUnits = 512.0;  // per octave
constexpr int kLogZero = 32768;

uint16_t log_code(double v) {
  if (!(v > 0.0)) return 0;
  const double k = std::nearbyint(std::log2(v) * kLogUnits) + kLogZero;
  return static_cast<uint16_t>(std::clamp(k, 1.0, 65535.0));
}
double log_value(uint16_t k) { return k == 0 ? 0.0 : std::exp2((static_cast<double>(k) - kLogZero) / kLogUnits); }

uint8_t shape_code(double shape) { return static_cast<uint8_t>(std::clamp(std::nearbyint(shape * 100.0), 0.0, 255.0)); }

size_t per_gof_bytes(uint32_t levels, bool rate_fits) {
  const size_t subbands = 3 + 3 * size_t{levels};
  return 2 * (size_t{levels} + 1) + subbands * (rate_fits ? 8 : 5);
}

constexpr size_t kFixedBytes = 1 + 1 + 4 + 1;

}  // namespace

uint64_t model_chunk_bytes(uint32_t gofs, uint32_t levels, bool rate_fits) {
  return kChunkOverhead + kFixedBytes + uint64_t{gofs} * per_gof_bytes(levels, rate_fits);
}

std::vector<uint8_t> serialize_model(std::span<const SubbandReport> subbands, uint32_t gofs, uint32_t levels,
                                     bool rate_fits) {
  const size_t per_gof = 3 + 3 * size_t{levels};
  ByteWriter w;
  // Sized once (also keeps g++ 12's -Wstringop-overflow from a false alarm
  // on the first small inserts into an empty vector).
  w.bytes().reserve(kFixedBytes + size_t{gofs} * per_gof_bytes(levels, rate_fits));
  w.write_le(kLayoutVersion);
  w.write_le(static_cast<uint8_t>(rate_fits ? 1 : 0));
  w.write_le(gofs);
  w.write_le(static_cast<uint8_t>(levels));
  for (uint32_t g = 0; g < gofs; ++g) {
    const size_t base = size_t{g} * per_gof;
    // A GOF without a report (cannot happen in the encoder) codes as zeros.
    auto at = [&](size_t b) { return base + b < subbands.size() ? subbands[base + b] : SubbandReport{}; };
    for (uint32_t level = 0; level <= levels; ++level) w.write_le(log_code(at(level == 0 ? 0 : 3 * level).correction));
    for (size_t b = 0; b < per_gof; ++b) {
      const SubbandReport s = at(b);
      w.write_le(log_code(s.sigma));
      w.write_le(shape_code(s.shape));
      if (rate_fits) {
        w.write_le(log_code(s.rate_sigma));
        w.write_le(shape_code(s.rate_shape));
      }
      w.write_le(log_code(s.predicted_bits));
    }
  }
  return std::move(w.bytes());
}

StatusOr<std::vector<SubbandReport>> parse_model(std::span<const uint8_t> payload, uint32_t gofs, uint32_t levels) {
  ByteReader r(payload);
  uint8_t version = 0, flags = 0, file_levels = 0;
  uint32_t file_gofs = 0;
  if (!r.read_le(&version) || !r.read_le(&flags) || !r.read_le(&file_gofs) || !r.read_le(&file_levels)) {
    return Corrupt("model chunk: {} bytes is too short", payload.size());
  }
  if (version != kLayoutVersion) return Unsupported("model chunk: layout version {}", version);
  if (flags > 1) return Unsupported("model chunk: unknown flags {:#x}", flags);
  if (file_gofs != gofs || file_levels != levels) {
    return Corrupt("model chunk: {} GOFs of {} levels, the file has {} of {}", file_gofs, file_levels, gofs, levels);
  }
  const bool rate_fits = flags & 1;
  if (r.remaining() != uint64_t{gofs} * per_gof_bytes(levels, rate_fits)) {
    return Corrupt("model chunk: {} bytes of subbands, expected {}", r.remaining(),
                   uint64_t{gofs} * per_gof_bytes(levels, rate_fits));
  }
  std::vector<SubbandReport> out;
  out.reserve(size_t{gofs} * (3 + 3 * size_t{levels}));
  std::vector<double> corrections(size_t{levels} + 1);
  for (uint32_t g = 0; g < gofs; ++g) {
    for (double& c : corrections) {
      uint16_t k = 0;
      r.read_le(&k);
      c = log_value(k);
    }
    for (uint32_t b = 0; b < 3 + 3 * levels; ++b) {
      SubbandReport s;
      s.gof = g;
      s.level = b < 3 ? 0 : 1 + (b - 3) / 3;
      s.axis = b % 3;
      s.correction = corrections[s.level];
      uint16_t sigma = 0, rate_sigma = 0, bits = 0;
      uint8_t shape = 0, rate_shape = 0;
      r.read_le(&sigma);
      r.read_le(&shape);
      if (rate_fits) {
        r.read_le(&rate_sigma);
        r.read_le(&rate_shape);
      }
      r.read_le(&bits);
      s.sigma = log_value(sigma);
      s.shape = shape / 100.0;
      s.rate_sigma = log_value(rate_sigma);
      s.rate_shape = rate_shape / 100.0;
      s.predicted_bits = log_value(bits);
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace meshseq::codec
