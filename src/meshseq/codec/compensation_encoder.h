// Encoder side of the geometry compensation: forming the clusters and
// estimating their displacement vectors.
//
// Clusters (the paper leaves this open): k-means over the vertices'
// displacement trajectories in the GOF, i.e. the concatenation over t of
// f_t(i) - f_ref(t)(i). The k-means objective is then exactly the energy
// left after compensation, so the clusters are those that compensation
// serves best. The labels are sent (docs/FORMAT.md): they cost about
// log2(N) bits per vertex per GOF before entropy coding, and much less after
// (labels are spatially coherent), and sending them keeps the decoder free
// of any clustering computation.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshseq/codec/compensation.h"

namespace meshseq::codec {

// frames: (count) frames of stride 3V; reference[t] = index of the frame
// that frame t is compensated onto (reference[0] unused). Returns one label
// per vertex in 0..clusters-1. Deterministic.
std::vector<uint8_t> cluster_trajectories(std::span<const float> frames, size_t stride,
                                          std::span<const uint32_t> reference, uint32_t clusters, unsigned threads);

// Mean displacement per cluster and frame, quantized with `step`.
Displacements estimate_displacements(std::span<const float> frames, size_t stride, std::span<const uint32_t> reference,
                                     std::span<const uint8_t> labels, uint32_t clusters, float step);

}  // namespace meshseq::codec
