// A morph-target animation in the form glTF viewers play, written as .glb or
// .gltf: each range of frames is one mesh (base positions and K morph
// targets, the faces shared) on its own node, animated by a LINEAR weights
// channel whose keys are frames of the sequence; several ranges show one at
// a time (each range's node has a STEP scale channel, 1 during its frames and
// 0 elsewhere). The glTF basis coder (meshseq/basis/gltf_basis.h) fills it;
// the glTF reader (formats.h) reads every file written here back, evaluating
// the animation at each frame's time as a viewer does.
//
// Compression (--gltf-compression):
//   kNone      float base, targets and weights: core glTF only;
//   kQuantize  KHR_mesh_quantization: base int16 normalized, targets int8 or
//              int16 normalized, dequantized by the node's scale and
//              translation; weights float;
//   kMeshopt   the same, every large buffer view compressed with
//              EXT_meshopt_compression (ATTRIBUTES; TRIANGLES for the faces;
//              the weights through the EXPONENTIAL filter with one exponent
//              per morph target).
// docs/FORMATS.md describes the layout and the extras the reader uses.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "meshseq/core/sequence.h"

namespace meshseq::io {

enum class GltfCompression { kMeshopt, kQuantize, kNone };

const char* gltf_compression_name(GltfCompression c);

// One morph target: POSITION deltas in the mesh's local units.
struct MorphTarget {
  // 32: float `values`; 8 or 16: normalized integers `quantized`, decoded as
  // q / 127 or q / 32767 (|q| at most that divisor).
  int bits = 32;
  std::vector<float> values;       // 3V
  std::vector<int16_t> quantized;  // 3V
  std::vector<float> normals;      // 3V NORMAL deltas, or empty (no normals)
};

// The frames [first_frame, first_frame + frame_count), drawn by one node.
struct MorphRange {
  uint32_t first_frame = 0;
  uint32_t frame_count = 0;
  // The node's transform: world = scale * local + translation (1 and 0
  // without quantization).
  double scale = 1.0;
  std::array<double, 3> translation{};
  // Base POSITION: `base` (float, kNone) or `base_quantized` (int16
  // normalized, q / 32767).
  std::vector<float> base;
  std::vector<int16_t> base_quantized;
  // 3V unit NORMAL (int8 normalized in the file when quantized), or empty.
  std::vector<float> base_normals;
  std::vector<MorphTarget> targets;
  // Frame numbers of the weight keys (absolute, increasing, the first one
  // first_frame; the last one the range's last frame or the next range's
  // first, so that playback interpolates across the boundary), and
  // targets.size() weights per key.
  std::vector<uint32_t> key_frames;
  std::vector<float> weights;
};

struct MorphAsset {
  uint32_t frame_count = 0;
  uint32_t vertex_count = 0;
  double frame_rate = 25.0;  // frame k is at time k / frame_rate
  const Connectivity* connectivity = nullptr;
  GltfCompression compression = GltfCompression::kMeshopt;
  bool normals = false;
  std::vector<MorphRange> ranges;
};

// The file's bytes: a .glb, or a .gltf with its buffer embedded as a data URI.
StatusOr<std::vector<uint8_t>> write_morph_asset(const MorphAsset& asset, bool binary);

// The glTF reader of formats.h on bytes in memory (`name` is the file name
// in messages; .glb when `binary`).
StatusOr<std::unique_ptr<FrameSource>> open_gltf_bytes(std::vector<uint8_t> bytes, bool binary,
                                                       const std::string& name);

}  // namespace meshseq::io
