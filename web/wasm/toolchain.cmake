# CMake toolchain of the WASM build (scripts/build_wasm.sh): Debian's
# emscripten, plus what the decoder needs to give the same bits as native.
#
# - Floating point: the codec relies on strict IEEE float with no fused
#   multiply-add contraction (the root CMakeLists.txt adds these flags to every
#   build; they are repeated here so the WASM build never depends on it).
# - fmt: meshseq_dec uses fmt header-only. The emscripten sysroot has no fmt,
#   and the host's /usr/include must not be put on the WASM include path (it
#   would shadow the sysroot's libc headers), so fmt/fmt-config.cmake copies
#   the host's fmt headers, and only those, into the build tree.
# - WASM SIMD, and -pthread with MESHSEQ_WASM_THREADS=ON (the decoder then
#   runs its worker threads, meshseq/core/parallel.h MESHSEQ_HAS_THREADS):
#   the root CMakeLists.txt adds them, on every configuration.
if(NOT DEFINED EMSCRIPTEN_ROOT_PATH)
  if(DEFINED ENV{EMSCRIPTEN})
    set(EMSCRIPTEN_ROOT_PATH "$ENV{EMSCRIPTEN}")
  else()
    set(EMSCRIPTEN_ROOT_PATH /usr/share/emscripten)
  endif()
endif()
include("${EMSCRIPTEN_ROOT_PATH}/cmake/Modules/Platform/Emscripten.cmake")

# -Wshadow=local (root CMakeLists.txt) is a GCC option that clang does not know.
set(CMAKE_C_FLAGS_INIT "-ffp-contract=off -fno-fast-math -Wno-unknown-warning-option")
set(CMAKE_CXX_FLAGS_INIT "-ffp-contract=off -fno-fast-math -Wno-unknown-warning-option")
set(fmt_DIR "${CMAKE_CURRENT_LIST_DIR}/fmt" CACHE PATH "fmt for the WASM build (headers copied from the host)")
