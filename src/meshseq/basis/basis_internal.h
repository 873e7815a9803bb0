// The glTF basis coder's per-range work (gltf_basis_range.cpp): the PCA of a
// frame range, and the range built at a step Delta (quantized targets and
// weights, K, the keys kept) with its estimated squared error. The driver and
// the rate control are gltf_basis.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "meshseq/basis/gltf_basis.h"
#include "meshseq/basis/pca.h"
#include "meshseq/io/gltf_morph.h"

namespace meshseq::basis::internal {

// lambda = kLambdaPerStep2 x Delta^2 per bit: dD/dR of a uniform quantizer
// of step Delta at high rate (D = Delta^2 / 12 per value, falling by 2 ln 2 D
// per bit).
inline constexpr double kLambdaPerStep2 = 0.11552453009332421;  // ln 2 / 6
// JSON bytes one more morph target costs (its accessor with min and max).
inline constexpr double kTargetJsonBytes = 190.0;

struct RangeModel {
  uint32_t first = 0;  // frames shown: [first, first + shown)
  uint32_t shown = 0;
  uint32_t span = 0;  // frames in the PCA: shown, and the next range's first frame
  TruncatedBasis pca;
  std::vector<double> max_u;  // per component, max |u_ij|
  std::vector<double> max_c;  // per component, max |s_j v_j(t)|
  double tail_energy = 0.0;   // the energy of the components not computed
  // The node's dequantization (float values): the translation, and the
  // smallest scale (the mean shape's half extent; the base may take a larger
  // one, build_range()).
  double scale = 1.0;
  std::array<double, 3> translation{};
  std::vector<float> base;  // the mean shape in float (none)
  double base_error = 0.0;  // squared error of `base` over the shown frames (none)
  // The faces (the sequence's), and with --normals the input's vertex
  // normals per frame of the span.
  const Connectivity* connectivity = nullptr;
  std::vector<float> normals;
};

// The PCA of frames [first, first + span) of `s`, `components` at most.
RangeModel model_range(const Sequence& s, uint32_t first, uint32_t shown, uint32_t span, uint32_t components,
                       const GltfBasisOptions& options);

struct RangeBuild {
  io::MorphRange range;
  double distortion = 0.0;  // estimated squared error of the frames of the span
  bool wants_more = false;  // K is at the cap and one more target would pay for itself
  size_t k = 0;             // the components kept
  RangeReport report;
};

// The range at step `delta`; K by D + lambda R, or `fixed_k` (as far as the
// range has components).
RangeBuild build_range(const RangeModel& model, double delta, const GltfBasisOptions& options,
                       std::optional<size_t> fixed_k = std::nullopt);

// Area-weighted vertex normals of one frame (unit length; 0 for isolated
// vertices).
void vertex_normals(std::span<const float> xyz, const Connectivity& c, std::span<float> out);

}  // namespace meshseq::basis::internal
