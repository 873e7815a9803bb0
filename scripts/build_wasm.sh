#!/usr/bin/env bash
# Builds the WASM decoder with Debian's emscripten (3.1.6) into web/dist/:
#   web/dist/msq_wasm.js    the emscripten glue (ES module, web and worker)
#   web/dist/msq_wasm.wasm  the decoder-only library, whose C API's decoding
#                           functions (include/meshseq/meshseq_c.h) are exported
# The library is compiled by CMake (MESHSEQ_DECODER_ONLY=ON, toolchain
# web/wasm/toolchain.cmake) in build-wasm/ (or $MESHSEQ_WASM_BUILD_DIR);
# web/wasm/msq_wasm.cpp (the layout checks of what msq.js reads) is compiled
# and linked here. Incremental: links only when an input
# changed. The native build runs this script too when emcc is installed
# (web/CMakeLists.txt). MESHSEQ_WASM_JOBS sets the parallel jobs (default 2).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
build=${MESHSEQ_WASM_BUILD_DIR:-build-wasm}
out=web/dist
jobs=${MESHSEQ_WASM_JOBS:-2}
# Debian's emscripten finds its JavaScript dependencies (acorn) here.
export NODE_PATH=${NODE_PATH:-/usr/share/nodejs}

if ! command -v emcc >/dev/null || ! command -v em++ >/dev/null; then
  echo "build_wasm: emcc not found (apt-get install emscripten; scripts/deps.sh installs it)" >&2
  exit 1
fi

cmake -S . -B "$build" -DCMAKE_TOOLCHAIN_FILE="$root/web/wasm/toolchain.cmake" \
  -DCMAKE_BUILD_TYPE=Release -DMESHSEQ_DECODER_ONLY=ON >/dev/null
cmake --build "$build" --target meshseq_dec -j "$jobs" >/dev/null

lib="$build/src/meshseq/libmeshseq_decoder.a"
exports=_malloc,_free,_msq_last_error,_msq_status_name,_msq_version,_msq_decode_options_init
exports+=,_msq_decoder_open,_msq_decoder_close,_msq_decoder_header,_msq_decoder_faces
exports+=,_msq_decoder_decode_gof,_msq_decoder_read_frame

mkdir -p "$out"
inputs=("$lib" web/wasm/msq_wasm.cpp include/meshseq/meshseq.h include/meshseq/meshseq_c.h scripts/build_wasm.sh)
stale=0
for f in "${inputs[@]}"; do
  [ "$out/msq_wasm.wasm" -nt "$f" ] || stale=1
done
[ -f "$out/msq_wasm.js" ] || stale=1
if [ "$stale" = 1 ]; then
  # Same floating-point rules as the native build: IEEE float, no contraction.
  em++ -std=c++20 -O3 -DNDEBUG -ffp-contract=off -fno-fast-math -msimd128 \
    -Wall -Wextra -Wpedantic \
    -Iinclude -I"$build/include" \
    web/wasm/msq_wasm.cpp "$lib" -o "$out/msq_wasm.js" \
    -sMODULARIZE=1 -sEXPORT_ES6=1 -sEXPORT_NAME=createMsqWasm \
    -sENVIRONMENT=web,worker -sFILESYSTEM=0 \
    -sALLOW_MEMORY_GROWTH=1 -sMAXIMUM_MEMORY=4GB \
    -sEXPORTED_FUNCTIONS="$exports" -sEXPORTED_RUNTIME_METHODS=UTF8ToString,stringToUTF8,lengthBytesUTF8
  echo "build_wasm: $out/msq_wasm.js, $out/msq_wasm.wasm ($(stat -c %s "$out/msq_wasm.wasm") bytes)"
fi
