// The paper's "TG" baseline: a static mesh coder applied to every frame on
// its own (Touma and Gotsman, "Triangle mesh compression", GI 1998).
//
// Per frame, exactly what a static coder would write for that frame alone:
// the connectivity (connectivity::encode, Touma-Gotsman when the library has
// it), the frame's bounding box, and the positions quantized to `bits` bits
// on it, predicted by the parallelogram rule in the traversal order of the
// decoded connectivity and range coded with fresh adaptive contexts. Nothing
// is shared between frames except the file header (frame and vertex counts).
//
// Vertex order: like any static coder (and Draco), TG renumbers vertices. By
// default the permutation back to the input order is not counted (the
// benchmark carries it in the uncounted correspondence file, as the paper's
// TG did not send one); keep_vertex_order codes it inside every frame.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "rd_common.h"

namespace meshseq::rd {

struct TgOptions {
  int bits = 12;                      // quantization bits per coordinate (1..24)
  std::string connectivity = "auto";  // tg, index-delta, auto
  bool keep_vertex_order = false;
};

// Encodes; `order` receives the correspondence when the decoder's vertex
// order differs from the input's (empty otherwise).
StatusOr<EncodeReport> tg_encode(const Sequence& sequence, const TgOptions& options, std::vector<uint8_t>* file,
                                 Correspondence* order);

// Decodes to the input vertex order (`order` required when the file says the
// vertices were renumbered).
StatusOr<Sequence> tg_decode(std::span<const uint8_t> file, const Correspondence* order, const std::string& name);

}  // namespace meshseq::rd
