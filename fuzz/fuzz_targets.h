// The fuzz targets: each takes arbitrary bytes, drives one decoder or reader
// of meshseq with them, and aborts (fuzz_common.h) if the library breaks its
// guarantee (docs/ROBUSTNESS.md): a crash, an out-of-bounds access or
// undefined behaviour (caught by ASan/UBSan), an exception out of the API,
// a failure without one clear message, or output that violates the format's
// invariants. They return 0 (libFuzzer's convention).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace meshseq::fuzz {

// The .msq decoder as a whole: Decoder::open, report(), every frame in order
// and in a seeking order (which must agree). Inputs whose chunk CRCs fail are
// decoded a second time with the CRCs recomputed, so mutations reach the
// parsers behind the checksum.
int msq_decoder(const uint8_t* data, size_t size);
// The entropy decoders alone: one GOF chunk payload (decode_gof_payload),
// the coefficient decoders on a layout chosen by the input, the range
// decoder and its integer models on a symbol program, and an encode/decode
// round trip of that program.
int entropy(const uint8_t* data, size_t size);
// connectivity::decode; a decoded mesh must re-encode and decode to the same
// faces.
int connectivity(const uint8_t* data, size_t size);
// The readers, through io::open_source() on a temporary file.
int pc2_reader(const uint8_t* data, size_t size);
int mdd_reader(const uint8_t* data, size_t size);
int obj_reader(const uint8_t* data, size_t size);
int gltf_reader(const uint8_t* data, size_t size);  // .glb when the bytes start with "glTF"
// The C API's decoder (meshseq_c.h) against the C++ Decoder: the same
// outcome, message, header, faces and bits (corpus: msq_decoder's).
int c_api(const uint8_t* data, size_t size);
// A small sequence and encoder options from the input -> encode -> decode:
// decoding must succeed, equal the encoder's reconstruction bit for bit, and
// stay within the error bound of the steps stored in the file.
int roundtrip(const uint8_t* data, size_t size);

struct Target {
  const char* name;  // also the folder under fuzz/corpus and fuzz/regressions
  int (*run)(const uint8_t* data, size_t size);
};
std::span<const Target> all_targets();

}  // namespace meshseq::fuzz
