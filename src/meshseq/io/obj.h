// Wavefront OBJ, the subset an animated mesh needs: `v x y z` positions and
// `f` faces (`f a b c`, `f a/b/c`, `f a//c`, `f a/b`, negative = relative
// indices, polygons fan-triangulated). vt, vn, vp, g, o, s, usemtl, mtllib,
// l, p and comments are skipped. Coordinates are parsed with std::from_chars
// straight to float32, so full double-precision text is rounded once,
// correctly, to the nearest float; the writer prints the shortest text that
// reads back as the same float, so float32 values round-trip bit-exactly.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "meshseq/core/sequence.h"

namespace meshseq::io {

struct ObjMesh {
  std::vector<float> positions;        // 3 per vertex, in file order
  std::vector<Triangle> triangles;     // 0-based
  uint64_t polygons_triangulated = 0;  // faces of more than 3 corners

  uint32_t vertex_count() const { return static_cast<uint32_t>(positions.size() / 3); }
};

// Parses OBJ text (untrusted). Errors are "name: line N: ...". Every face
// index is checked against the vertices of the file. `mesh` is cleared first
// (its buffers are reused).
Status parse_obj(std::string_view text, std::string_view name, ObjMesh* mesh);

// Reads and parses a whole OBJ file.
Status read_obj_file(const std::string& path, ObjMesh* mesh);

// Appends the OBJ text of one frame: a comment line `header` (if not empty),
// one `v` line per vertex, one `f` line per triangle (1-based).
void append_obj_text(std::span<const float> xyz, const Connectivity& connectivity, std::string_view header,
                     std::string* out);

}  // namespace meshseq::io
