// Fuzz target: connectivity::decode (both methods, chosen by the stream's
// first byte). The input is a u16 vertex count (what the container's header
// would say) followed by the connectivity chunk's payload.
#include <algorithm>

#include "fuzz_common.h"
#include "fuzz_targets.h"
#include "meshseq/codec/coding_graph.h"
#include "meshseq/connectivity/connectivity_coder.h"

namespace meshseq::fuzz {

int connectivity(const uint8_t* data, size_t size) {
  Bytes in(data, size);
  const uint32_t vertex_count = in.u16();
  const std::span<const uint8_t> bytes = in.rest();
  connectivity::DecodeLimits limits;
  limits.max_vertices = 1u << 14;
  limits.max_triangles = 1u << 16;
  auto decoded = connectivity::decode(bytes, vertex_count, limits);
  if (!decoded.ok()) {
    check_failure(decoded.status());
    return 0;
  }
  const Connectivity& c = decoded->connectivity;
  FUZZ_CHECK(c.vertex_count == vertex_count, "vertex count {} for {}", c.vertex_count, vertex_count);
  FUZZ_CHECK(c.triangles.size() <= limits.max_triangles, "{} triangles beyond the limit", c.triangles.size());
  FUZZ_CHECK(validate_connectivity(c).ok(), "index out of range: {}", validate_connectivity(c).message());
  FUZZ_CHECK(decoded->permutation_bytes <= bytes.size(), "permutation of {} bytes", decoded->permutation_bytes);
  const auto& order = decoded->traversal_order;
  if (!order.empty()) {
    FUZZ_CHECK(order.size() == vertex_count, "traversal order of {} vertices", order.size());
    std::vector<uint8_t> seen(vertex_count, 0);
    for (uint32_t v : order) {
      FUZZ_CHECK(v < vertex_count && !seen[v], "traversal order is not a permutation");
      seen[v] = 1;
    }
  }
  // What the codec builds from it (the default profile's coding graph).
  const codec::CodingGraph graph = codec::make_breadth_first_graph(c);
  FUZZ_CHECK(graph.order.size() == vertex_count, "coding order of {} vertices", graph.order.size());

  // Whatever decoded is a mesh the encoders take, and it comes back.
  for (auto method : {connectivity::Method::kToumaGotsman, connectivity::Method::kIndexDelta}) {
    connectivity::EncodeOptions options;
    options.method = method;
    auto encoded = connectivity::encode(c, options);
    FUZZ_CHECK(encoded.ok(), "decoded mesh does not re-encode: {}", encoded.status().message());
    auto again = connectivity::decode(encoded->bytes, vertex_count, limits);
    FUZZ_CHECK(again.ok(), "re-encoded mesh does not decode: {}", again.status().message());
    FUZZ_CHECK(same_faces(again->connectivity, c), "re-encoded mesh decodes to other faces");
    if (method == connectivity::Method::kIndexDelta) {
      FUZZ_CHECK(again->connectivity == c, "index delta coder changed the face order");
    }
  }
  return 0;
}

}  // namespace meshseq::fuzz
