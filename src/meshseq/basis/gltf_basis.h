// The glTF basis coder (`meshseq encode -o OUT.glb|OUT.gltf`): a standard
// glTF that every viewer plays, whose mesh holds K morph targets forming a
// basis of the animation (the principal components of the frames about their
// mean shape, pca.h) and whose animation gives each frame's K weights on a
// LINEAR channel (io/gltf_morph.h is the file's layout).
//
// Everything is chosen from one step Delta (position units), as in
// high-rate theory every quantized value then adds the same squared error:
//   - the targets: u_j quantized with step Delta / s_j, as int8 when that
//     fits, else int16 (KHR_mesh_quantization), or float with
//     --gltf-compression none;
//   - the weights: step Delta (in position units; a power of two in weight
//     units, so the EXPONENTIAL filter stores them exactly);
//   - K: per frame range, the K minimising D + lambda R, D the squared error
//     (quantization plus the components left out), R the bits of the targets
//     and weights measured by compressing them, lambda = (ln 2 / 6) Delta^2
//     (the slope of a uniform quantizer at high rate);
//   - the keys: a key is dropped where LINEAR interpolation between its
//     neighbours costs less squared error than lambda x its bits.
// Rate control searches Delta: --kg E makes the KG error of what a viewer
// shows (measured by reading the file back) E within 3 %, --bpvf R makes the
// file (every byte) R within 1 % (or 0.5 % of its size) -- the .msq
// encoder's final tolerances (codec/rate/rate_controller.cpp); --quality Q sets
// Delta = bounding-box diagonal x 2^-Q. Where the target cannot be met that
// closely (--gltf-compression none has no quantizer: only K and the keys
// move), the nearest file on the right side is kept: the smallest with an
// error at most E, the most accurate within R.
//
// Long sequences: frame ranges of at most max_range_frames, each with its
// own basis on its own node (shown only during its frames); a range whose
// best K would exceed max_targets is split in two and coded again.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "meshseq/core/sequence.h"
#include "meshseq/io/gltf_morph.h"
#include "meshseq/metrics/metrics.h"

namespace meshseq::basis {

struct GltfBasisOptions {
  std::optional<double> target_kg;    // KG error in percent
  std::optional<double> target_bpvf;  // bits per vertex per frame, every byte of the file
  double quality = 10.0;              // neither: Delta = bbox diagonal x 2^-quality
  io::GltfCompression compression = io::GltfCompression::kMeshopt;
  bool normals = false;  // NORMAL in the base and the targets (viewers compute them otherwise)
  // Morph targets per range: three.js keeps a mesh's targets in a texture
  // array, one layer each, and WebGL 2 guarantees 256 layers.
  uint32_t max_targets = 256;
  // Frames per range at most (the PCA costs 3V x frames^2).
  uint32_t max_range_frames = 512;
};

struct RangeReport {
  uint32_t first_frame = 0;
  uint32_t frames = 0;
  uint32_t targets = 0;
  uint32_t targets8 = 0;  // int8 targets (the others int16, or float with none)
  uint32_t keys = 0;      // weight keys kept
};

struct GltfBasisResult {
  uint64_t bytes = 0;
  uint32_t frames = 0;
  uint32_t vertices = 0;
  ErrorMetrics error;  // of what a viewer shows: the file read back
  double seconds = 0.0;
  double step = 0.0;      // Delta
  uint32_t attempts = 0;  // files built by the rate control
  std::vector<RangeReport> ranges;
  double bpvf() const { return 8.0 * static_cast<double>(bytes) / (double(vertices) * double(frames)); }
};

Status validate_options(const GltfBasisOptions& options);

// Encodes `source` (which needs faces) into the glTF bytes `out` (.glb when
// `binary`, else .gltf with the buffer embedded).
StatusOr<GltfBasisResult> encode_gltf_basis(FrameSource& source, bool binary, const GltfBasisOptions& options,
                                            std::vector<uint8_t>* out);

// The same into `path` (.glb or .gltf), atomically; an existing file is
// refused without `overwrite`, before any work.
StatusOr<GltfBasisResult> encode_gltf_basis_file(FrameSource& source, const std::string& path, bool overwrite,
                                                 const GltfBasisOptions& options);

}  // namespace meshseq::basis
