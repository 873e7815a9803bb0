// EXT_meshopt_compression's streams, through libmeshoptimizer (Debian's
// libmeshoptimizer-dev; its encoders and decoders are the extension's
// reference). The decoder takes untrusted input: every parameter the library
// asserts on is checked here first, so a hostile file gets an error, never
// an abort.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "meshseq/core/status.h"

namespace meshseq::io::internal {

enum class MeshoptMode { kAttributes, kTriangles, kIndices };
enum class MeshoptFilter { kNone, kOctahedral, kQuaternion, kExponential };

// The extension's names ("ATTRIBUTES", "EXPONENTIAL", ...); false when unknown.
bool meshopt_mode_from_name(const std::string& name, MeshoptMode* mode);
bool meshopt_filter_from_name(const std::string& name, MeshoptFilter* filter);

// Decodes `count` elements of `stride` bytes into `out` (count * stride
// bytes). `what` prefixes the errors ("a.glb: buffer view 3").
Status meshopt_decode(std::span<const uint8_t> encoded, size_t count, size_t stride, MeshoptMode mode,
                      MeshoptFilter filter, std::span<uint8_t> out, const std::string& what);

// ATTRIBUTES mode: `data` holds count elements of `stride` bytes (a multiple
// of 4, at most 256).
std::vector<uint8_t> meshopt_encode_attributes(std::span<const uint8_t> data, size_t count, size_t stride);
// TRIANGLES mode (the stream does not depend on the index size the decoder
// writes, 2 or 4 bytes).
std::vector<uint8_t> meshopt_encode_triangles(std::span<const uint32_t> indices, size_t vertex_count);
// INDICES mode (any index sequence; for triangles in an unoptimised order
// often smaller than TRIANGLES).
std::vector<uint8_t> meshopt_encode_index_sequence(std::span<const uint32_t> indices, size_t vertex_count);

// The EXPONENTIAL filter's format (a 32-bit value holds a 24-bit signed
// mantissa m and an 8-bit exponent e, value = m 2^e), for rows of `columns`
// floats with one exponent per column: the largest exponent that represents
// every value of the column exactly, raised only as far as its largest value
// needs (then the column is rounded). A quantizer that puts a column on a
// grid of 2^p makes it exact with a small mantissa, which the attribute codec
// then compresses. (libmeshoptimizer 0.18's encoder shares the exponent
// within a row, not a column.)
std::vector<uint32_t> encode_exp_columns(std::span<const float> values, size_t columns);

}  // namespace meshseq::io::internal
