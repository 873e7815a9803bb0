// The WASM decoder's module: the decoder-only library with the C API of
// meshseq/meshseq_c.h (scripts/build_wasm.sh exports its decoding functions;
// web/msq.js calls them). This file adds no function of its own: it pins the
// layout of the structs msq.js reads and writes in the WASM heap, so that a
// change of the C API fails here, at build time, rather than in the browser.
#include <cstddef>

#include "meshseq/meshseq_c.h"

// msq.js writes these fields of msq_decode_options (after
// msq_decode_options_init)...
static_assert(offsetof(msq_decode_options, threads) == 0);
static_assert(offsetof(msq_decode_options, max_vertices) == 4);
static_assert(offsetof(msq_decode_options, max_gof_bytes) == 16);
static_assert(offsetof(msq_decode_options, copy_input) == 24);
static_assert(sizeof(msq_decode_options) <= 32);
// ...and reads these of msq_header.
static_assert(sizeof(msq_profile) == 4);
static_assert(offsetof(msq_header, format_version) == 0);
static_assert(offsetof(msq_header, frame_count) == 4);
static_assert(offsetof(msq_header, vertex_count) == 8);
static_assert(offsetof(msq_header, face_count) == 12);
static_assert(offsetof(msq_header, gof_size) == 16);
static_assert(offsetof(msq_header, gof_count) == 20);
static_assert(offsetof(msq_header, levels) == 24);
static_assert(offsetof(msq_header, clusters) == 28);
static_assert(offsetof(msq_header, profile) == 32);
static_assert(offsetof(msq_header, compensation) == 36);
static_assert(offsetof(msq_header, frame_rate) == 40);
static_assert(offsetof(msq_header, start_time) == 48);
static_assert(offsetof(msq_header, bbox_diagonal) == 56);
static_assert(sizeof(msq_header) <= 64);
// Pointers and size_t are 4 bytes in the WASM heap (msq.js reads out-params
// as 32-bit words).
static_assert(sizeof(void*) == 4 && sizeof(size_t) == 4);
