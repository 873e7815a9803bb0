#!/usr/bin/env bash
# Builds the WASM decoder with Debian's emscripten (3.1.6) into web/dist/, in
# two variants that msq.js chooses between:
#   web/dist/msq_wasm.js, msq_wasm.wasm      one thread: any page or worker
#   web/dist/mt/msq_wasm_mt.mjs, msq_wasm_mt.wasm, msq_wasm_mt.worker.js
#                                            threads (-pthread, a pool of up to
#                                            4 workers): Node, and pages and
#                                            their workers that are cross-origin
#                                            isolated (SharedArrayBuffer)
# The threaded glue is an ES module (.mjs) and its pool workers' script a
# CommonJS one in Node (dist/mt/package.json says so): how emscripten 3.1.6's
# glue runs there (msq.js gives it the require and __dirname it expects).
# Each is the decoder-only library, whose C API's decoding functions
# (include/meshseq/meshseq_c.h) are exported. The libraries are compiled by
# CMake (MESHSEQ_DECODER_ONLY=ON, toolchain web/wasm/toolchain.cmake, one
# unity build each) in build-wasm/ and build-wasm/mt/ (or
# $MESHSEQ_WASM_BUILD_DIR); web/wasm/msq_wasm.cpp (the layout checks of what
# msq.js reads) is compiled and linked here. Incremental: links only when an
# input changed. The native build runs this script too when emcc is
# installed (web/CMakeLists.txt). MESHSEQ_WASM_JOBS sets the parallel jobs
# (default 2).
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

exports=_malloc,_free,_msq_last_error,_msq_status_name,_msq_version,_msq_decode_options_init
exports+=,_msq_decoder_open,_msq_decoder_close,_msq_decoder_header,_msq_decoder_faces
exports+=,_msq_decoder_decode_gof,_msq_decoder_read_frame
mkdir -p "$out"

# variant OUTPUT(without extension) GLUE_EXTENSION LIBRARY_BUILD_DIR THREADS(ON|OFF) [LINK FLAGS...]
variant() {
  local name=$1 ext=$2 dir=$3 threads=$4
  shift 4
  cmake -S . -B "$dir" -DCMAKE_TOOLCHAIN_FILE="$root/web/wasm/toolchain.cmake" -DMESHSEQ_WASM_THREADS="$threads" \
    -DCMAKE_BUILD_TYPE=Release -DMESHSEQ_DECODER_ONLY=ON -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8 >/dev/null
  cmake --build "$dir" --target meshseq_dec -j "$jobs" >/dev/null
  local lib="$dir/src/meshseq/libmeshseq_decoder.a"
  local inputs=("$lib" web/wasm/msq_wasm.cpp include/meshseq/meshseq.h include/meshseq/meshseq_c.h scripts/build_wasm.sh)
  local stale=0 f
  for f in "${inputs[@]}"; do
    [ "$name.wasm" -nt "$f" ] || stale=1
  done
  [ -f "$name.$ext" ] || stale=1
  [ "$stale" = 1 ] || return 0
  # Same floating-point rules as the native build: IEEE float, no contraction.
  em++ -std=c++20 -O3 -DNDEBUG -ffp-contract=off -fno-fast-math -msimd128 \
    -Wall -Wextra -Wpedantic \
    -Iinclude -I"$dir/include" \
    web/wasm/msq_wasm.cpp "$lib" -o "$name.$ext" \
    -sMODULARIZE=1 -sEXPORT_ES6=1 -sEXPORT_NAME=createMsqWasm \
    -sFILESYSTEM=0 \
    -sALLOW_MEMORY_GROWTH=1 -sMAXIMUM_MEMORY=4GB "$@" \
    -sEXPORTED_FUNCTIONS="$exports" -sEXPORTED_RUNTIME_METHODS=UTF8ToString,stringToUTF8,lengthBytesUTF8
  echo "build_wasm: $name.$ext, $name.wasm ($(stat -c %s "$name.wasm") bytes)"
}

variant "$out/msq_wasm" js "$build" OFF -sENVIRONMENT=web,worker
# Threads: a pool of workers started with the module, as many as the cores
# up to 4 (msq.js gives the decoder that many threads); a thread beyond the
# pool fails to start instead of waiting for the event loop (STRICT=2), and
# the decoder then does the work on the threads it has. Memory can grow as in
# the one-thread build (the warning about JavaScript reading a growable
# shared heap concerns msq.js's few reads, which take fresh views).
mkdir -p "$out/mt"
echo '{ "type": "commonjs" }' >"$out/mt/package.json"
variant "$out/mt/msq_wasm_mt" mjs "$build/mt" ON -sENVIRONMENT=web,worker,node -pthread -Wno-pthreads-mem-growth \
  '-sPTHREAD_POOL_SIZE=Math.min(4,(typeof navigator=="object"&&navigator.hardwareConcurrency)||2)' \
  -sPTHREAD_POOL_SIZE_STRICT=2
