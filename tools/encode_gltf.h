// `meshseq encode` into a .glb or .gltf: the glTF basis coder
// (meshseq/basis/gltf_basis.h), called from cmd_encode.cpp's branch on the
// output's extension.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace meshseq::cli {

struct EncodeGltfRequest {
  std::string input, mesh, output, report_path;
  std::optional<double> target_bpvf, target_kg;
  double quality = 10.0;
  std::string compression = "meshopt";  // meshopt, quantize or none
  bool normals = false;
  uint32_t range_frames = 512, max_targets = 256;  // GltfBasisOptions' max_range_frames, max_targets
  bool overwrite = false;
};

int run_encode_gltf(const EncodeGltfRequest& r);

}  // namespace meshseq::cli
