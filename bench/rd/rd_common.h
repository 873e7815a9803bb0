// Shared pieces of the rate-distortion baselines (bench/rd): loading a whole
// sequence, writing a decoded one, the small file framing every baseline
// uses, and vertex orders over a connectivity.
//
// Every baseline writes one file whose size is what the benchmark counts: a
// decoder given that file alone (plus, for the per-frame coders that reorder
// vertices, the uncounted correspondence file that stands in for the user's
// own vertex ids, as for Draco) rebuilds the sequence.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "meshseq/connectivity/connectivity_coder.h"
#include "meshseq/core/byte_io.h"
#include "meshseq/core/sequence.h"
#include "meshseq/core/status.h"

namespace meshseq::rd {

// Reads every frame of any format meshseq reads; the sequence must have faces
// (point caches need `mesh`).
StatusOr<Sequence> load_sequence(const std::string& path, const std::string& mesh);

// Writes a decoded sequence (any format open_sink() writes, e.g. .pc2).
Status write_sequence(const std::string& path, const Sequence& sequence);

// Connectivity method chosen on the command line: "tg", "index-delta", or
// "auto" (Touma-Gotsman when the library has it, else the interim coder).
StatusOr<connectivity::Method> parse_connectivity_method(const std::string& name);
const char* connectivity_method_name(connectivity::Method m);
// Encodes with `method`; for "auto" falls back to the interim coder when the
// library answers Unsupported for Touma-Gotsman.
StatusOr<connectivity::Encoded> encode_connectivity(const Connectivity& c, const std::string& method,
                                                    bool keep_vertex_order, connectivity::Method* used);

// The order a per-frame geometry coder visits vertices in: the decoder's
// traversal order when the connectivity coder has one, otherwise a
// breadth-first order over the triangles (seeds in index order, so every
// vertex, isolated ones included, appears once).
std::vector<uint32_t> coding_order(const connectivity::Decoded& decoded);
std::vector<uint32_t> breadth_first_order(const Connectivity& c);

// File framing: 4-byte magic, u8 version, then coder fields.
void write_magic(ByteWriter& w, std::string_view magic);
Status read_magic(ByteReader& r, std::string_view magic, const std::string& name);

// A length-prefixed (varint) block, as every baseline stores its streams.
void write_block(ByteWriter& w, std::span<const uint8_t> bytes);
Status read_block(ByteReader& r, std::span<const uint8_t>* out, const std::string& what);

// The uncounted side file of per-frame coders that reorder vertices: for each
// frame, decoded point p is input vertex ids[p].
struct Correspondence {
  std::vector<std::vector<uint32_t>> frames;  // one list per frame
};
Status write_correspondence(const std::string& path, const Correspondence& c);
StatusOr<Correspondence> read_correspondence(const std::string& path);

// Writes an encode report (JSON) with the fields the benchmark reads.
struct EncodeReport {
  std::string coder, params;
  uint64_t bytes = 0;
  uint64_t connectivity_bytes = 0;  // total over the file (per frame coders: all frames)
  std::string connectivity_method;
  double seconds = 0.0;
};
Status write_report(const std::string& path, const EncodeReport& r);

}  // namespace meshseq::rd
