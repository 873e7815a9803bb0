// Pieces of the glTF reader (gltf.cpp): the loaded document with its
// EXT_meshopt_compression views decoded, accessors checked against their
// views, and the animation evaluation a viewer does (samplers, node
// transforms). Not part of the public API.
#pragma once

#include <tiny_gltf.h>

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "meshseq/core/status.h"

namespace meshseq::io::internal {

int gltf_component_size(int type);

// An accessor checked against its view and buffer; read without checks.
struct AccessorView {
  size_t count = 0;
  int components = 1;
  int component_type = TINYGLTF_COMPONENT_TYPE_FLOAT;
  bool normalized = false;        // integers: q / max (the core spec's formulas) rather than q
  const uint8_t* data = nullptr;  // nullptr: zeros (then maybe sparse values)
  size_t stride = 0;
  size_t sparse_count = 0;
  const uint8_t* sparse_indices = nullptr;
  int sparse_index_type = 0;
  const uint8_t* sparse_values = nullptr;

  size_t element_bytes() const { return size_t(gltf_component_size(component_type)) * components; }
  bool empty() const { return !data && !sparse_count; }
  // Elements [first, first + n) as floats, components interleaved.
  void read_floats(size_t first, size_t n, float* out) const;
  uint32_t read_index(size_t i) const;  // indices are never sparse here
};

// The model as tinygltf parsed it plus the decoded EXT_meshopt_compression
// views, which replace the bytes of their (fallback) buffers.
struct GltfDocument {
  std::string path;
  tinygltf::Model model;
  std::map<int, std::vector<uint8_t>> decoded_views;
  uint64_t file_bytes = 0;  // every file read (for info)
};

// Parses `bytes` (a .glb or .gltf; external buffers next to `path`).
StatusOr<GltfDocument> load_gltf_document(const std::string& path, bool binary, std::vector<uint8_t> bytes);

class GltfChecker {
 public:
  explicit GltfChecker(const GltfDocument& doc) : doc_(doc), m_(doc.model), path_(doc.path) {}

  // The bytes [offset, offset + length) of buffer view `index`.
  StatusOr<const uint8_t*> view_bytes(int index, uint64_t offset, uint64_t length, const std::string& what) const;
  // Accessor `index` of `type` (TINYGLTF_TYPE_*) and one of `component_types`.
  StatusOr<AccessorView> accessor(int index, int type, std::initializer_list<int> component_types,
                                  const std::string& what) const;

 private:
  const GltfDocument& doc_;
  const tinygltf::Model& m_;
  const std::string& path_;
};

// One animation channel's sampler, ready to evaluate at any time.
struct Track {
  enum class Interpolation { kStep, kLinear, kCubic };
  Interpolation interpolation = Interpolation::kLinear;
  std::vector<float> times;  // strictly increasing
  AccessorView values;       // per key: `width` values (x3 for cubic: in-tangent, value, out-tangent)
  size_t width = 0;
  bool quaternion = false;  // rotation: LINEAR is a spherical interpolation

  // The `width` values at time t (clamped to the first and last keys).
  void sample(float t, float* out) const;
  float first_time() const { return times.front(); }
  float last_time() const { return times.back(); }
};

// The sampler `sampler` of `animation` as a track of `width` values per key
// (`type` the output accessor's type).
StatusOr<Track> load_track(const GltfChecker& check, const tinygltf::Animation& animation, int sampler, int type,
                           size_t width, const std::string& what);

// Column-major 4x4 matrices, in double.
using Matrix4 = std::array<double, 16>;
Matrix4 identity_matrix();
Matrix4 multiply(const Matrix4& a, const Matrix4& b);
bool is_identity(const Matrix4& m);
// Translation, rotation (unit quaternion x y z w) and scale as one matrix.
Matrix4 trs_matrix(const std::array<double, 3>& t, const std::array<double, 4>& r, const std::array<double, 3>& s);

}  // namespace meshseq::io::internal
