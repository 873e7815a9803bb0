#include "meshseq/io/gltf_meshopt.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace meshseq::io::internal {

namespace {

// The extension's exponent range ("encoders are expected to clamp").
constexpr int kMinExponent = -100;
constexpr int kMaxExponent = 100;
constexpr int32_t kMaxMantissa = (1 << 23) - 1;

}  // namespace

bool meshopt_mode_from_name(const std::string& name, MeshoptMode* mode) {
  if (name == "ATTRIBUTES") {
    *mode = MeshoptMode::kAttributes;
  } else if (name == "TRIANGLES") {
    *mode = MeshoptMode::kTriangles;
  } else if (name == "INDICES") {
    *mode = MeshoptMode::kIndices;
  } else {
    return false;
  }
  return true;
}

bool meshopt_filter_from_name(const std::string& name, MeshoptFilter* filter) {
  if (name.empty() || name == "NONE") {
    *filter = MeshoptFilter::kNone;
  } else if (name == "OCTAHEDRAL") {
    *filter = MeshoptFilter::kOctahedral;
  } else if (name == "QUATERNION") {
    *filter = MeshoptFilter::kQuaternion;
  } else if (name == "EXPONENTIAL") {
    *filter = MeshoptFilter::kExponential;
  } else {
    return false;
  }
  return true;
}

Status meshopt_decode(std::span<const uint8_t> encoded, size_t count, size_t stride, MeshoptMode mode,
                      MeshoptFilter filter, std::span<uint8_t> out, const std::string& what) {
  if (out.size() != count * stride) {
    return Internal("{}: EXT_meshopt_compression output of {} bytes for {} x {}", what, out.size(), count, stride);
  }
  // The extension's validity rules, which are also the library's asserts.
  if (mode == MeshoptMode::kAttributes) {
    if (stride == 0 || stride % 4 != 0 || stride > 256) {
      return Corrupt("{}: EXT_meshopt_compression ATTRIBUTES byteStride {} (a multiple of 4 up to 256)", what, stride);
    }
  } else {
    if (stride != 2 && stride != 4) {
      return Corrupt("{}: EXT_meshopt_compression index byteStride {} (2 or 4)", what, stride);
    }
    if (filter != MeshoptFilter::kNone) return Corrupt("{}: EXT_meshopt_compression filter on index data", what);
    if (mode == MeshoptMode::kTriangles && count % 3 != 0) {
      return Corrupt("{}: EXT_meshopt_compression TRIANGLES count {} is not a multiple of 3", what, count);
    }
  }
  if ((filter == MeshoptFilter::kOctahedral && stride != 4 && stride != 8) ||
      (filter == MeshoptFilter::kQuaternion && stride != 8)) {
    return Corrupt("{}: EXT_meshopt_compression filter with byteStride {}", what, stride);
  }
  if (count == 0) return {};
  int rc = 0;
  switch (mode) {
    case MeshoptMode::kAttributes:
      rc = meshopt_decodeVertexBuffer(out.data(), count, stride, encoded.data(), encoded.size());
      break;
    case MeshoptMode::kTriangles:
      rc = meshopt_decodeIndexBuffer(out.data(), count, stride, encoded.data(), encoded.size());
      break;
    case MeshoptMode::kIndices:
      rc = meshopt_decodeIndexSequence(out.data(), count, stride, encoded.data(), encoded.size());
      break;
  }
  if (rc != 0) {
    return Corrupt("{}: EXT_meshopt_compression stream of {} bytes does not decode to {} elements of {} bytes", what,
                   encoded.size(), count, stride);
  }
  switch (filter) {
    case MeshoptFilter::kNone:
      break;
    case MeshoptFilter::kOctahedral:
      meshopt_decodeFilterOct(out.data(), count, stride);
      break;
    case MeshoptFilter::kQuaternion:
      meshopt_decodeFilterQuat(out.data(), count, stride);
      break;
    case MeshoptFilter::kExponential:
      // The exponent range is part of the format; outside it the library's
      // bit trick would make garbage, so such words are refused.
      for (size_t i = 0; i < out.size(); i += 4) {
        int8_t e;
        std::memcpy(&e, out.data() + i + 3, 1);
        if (e < kMinExponent || e > kMaxExponent) {
          return Corrupt("{}: EXT_meshopt_compression EXPONENTIAL value {} has exponent {} (beyond +-100)", what, i / 4,
                         int{e});
        }
      }
      meshopt_decodeFilterExp(out.data(), count, stride);
      break;
  }
  return {};
}

std::vector<uint8_t> meshopt_encode_attributes(std::span<const uint8_t> data, size_t count, size_t stride) {
  std::vector<uint8_t> out(meshopt_encodeVertexBufferBound(count, stride));
  out.resize(meshopt_encodeVertexBuffer(out.data(), out.size(), data.data(), count, stride));
  return out;
}

std::vector<uint8_t> meshopt_encode_triangles(std::span<const uint32_t> indices, size_t vertex_count) {
  std::vector<uint8_t> out(meshopt_encodeIndexBufferBound(indices.size(), vertex_count));
  out.resize(meshopt_encodeIndexBuffer(out.data(), out.size(), indices.data(), indices.size()));
  return out;
}

std::vector<uint8_t> meshopt_encode_index_sequence(std::span<const uint32_t> indices, size_t vertex_count) {
  std::vector<uint8_t> out(meshopt_encodeIndexSequenceBound(indices.size(), vertex_count));
  out.resize(meshopt_encodeIndexSequence(out.data(), out.size(), indices.data(), indices.size()));
  return out;
}

std::vector<uint32_t> encode_exp_columns(std::span<const float> values, size_t columns) {
  std::vector<uint32_t> out(values.size());
  if (columns == 0) return out;
  const size_t rows = values.size() / columns;
  for (size_t c = 0; c < columns; ++c) {
    // The exponent the largest value needs (its mantissa within 23 bits), and
    // the largest exponent every value is a multiple of.
    int need = kMinExponent, exact = kMaxExponent;
    for (size_t r = 0; r < rows; ++r) {
      const float x = values[r * columns + c];
      if (x == 0.0f || !std::isfinite(x)) continue;
      int e = 0;
      std::frexp(x, &e);  // |x| < 2^e
      need = std::max(need, e - 23);
      // x = odd * 2^t: t = e - 24 + trailing zeros of the 24-bit significand.
      const auto significand = static_cast<uint32_t>(std::ldexp(std::fabs(static_cast<double>(x)), 24 - e));
      const int t = e - 24 + std::countr_zero(significand);
      exact = std::min(exact, t);
    }
    const int e = std::clamp(std::max(need, exact), kMinExponent, kMaxExponent);
    for (size_t r = 0; r < rows; ++r) {
      const double x = std::isfinite(values[r * columns + c]) ? values[r * columns + c] : 0.0;
      const double m = std::clamp(std::nearbyint(std::ldexp(x, -e)), double{-kMaxMantissa}, double{kMaxMantissa});
      const auto mi = static_cast<int32_t>(m);
      out[r * columns + c] = (static_cast<uint32_t>(static_cast<uint8_t>(static_cast<int8_t>(e))) << 24) |
                             (static_cast<uint32_t>(mi) & 0xFFFFFFu);
    }
  }
  return out;
}

}  // namespace meshseq::io::internal
