cmake_minimum_required(VERSION 3.20)
project(meshseq VERSION 0.1.0 LANGUAGES CXX)

# Build options. The defaults give the release tool plus the test suite.
option(MESHSEQ_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MESHSEQ_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(MESHSEQ_BUILD_TOOLS "Build the meshseq command-line tool" ON)
option(MESHSEQ_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MESHSEQ_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
option(MESHSEQ_DECODER_ONLY "Build only the decoder library (used for the WASM build)" OFF)
option(MESHSEQ_PCH "Precompiled headers for the libraries and the tests (faster builds)" ON)
# BUILD_SHARED_LIBS (CMake's own, OFF by default): the two libraries shared
# (libmeshseq.so.0, libmeshseq_decoder.so.0) instead of static.
option(BUILD_SHARED_LIBS "Build the libraries shared instead of static" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)
# meshseq/version.h, the one place the version is written (from project()).
configure_file(include/meshseq/version.h.in ${CMAKE_BINARY_DIR}/include/meshseq/version.h @ONLY)
# Installed programs and the Python module find the shared libraries in the
# prefix's library folder, wherever the prefix is moved.
if(BUILD_SHARED_LIBS AND NOT EMSCRIPTEN)
  file(RELATIVE_PATH _lib_from_bin /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
  set(CMAKE_INSTALL_RPATH "$ORIGIN/${_lib_from_bin}")
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings are errors in spirit: the tree is kept warning-free.
add_compile_options(-Wall -Wextra -Wpedantic)
# Locals shadowing locals: g++ names it -Wshadow=local, clang (the fuzz build)
# -Wshadow-uncaptured-local.
add_compile_options($<IF:$<CXX_COMPILER_ID:GNU>,-Wshadow=local,-Wshadow-uncaptured-local>)
# Encoder and decoder must compute bit-identical reconstructions on every
# platform (native, WASM): no fused multiply-add contraction, strict IEEE.
add_compile_options(-ffp-contract=off -fno-fast-math)
# The WASM decoder (web/wasm/toolchain.cmake, scripts/build_wasm.sh): WASM
# SIMD, and -pthread for its threaded variant (MESHSEQ_WASM_THREADS). Here, not
# in the toolchain's initial flags: those reach only a build directory's first
# configuration, and a directory configured before a flag was added went on
# building without it (a build/wasm of the native build made a decoder without
# SIMD, half as fast, into web/dist).
if(EMSCRIPTEN)
  add_compile_options(-msimd128)
  if(MESHSEQ_WASM_THREADS)
    add_compile_options(-pthread)
  endif()
endif()

if(MESHSEQ_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MESHSEQ_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(MESHSEQ_BUILD_TESTS AND NOT MESHSEQ_DECODER_ONLY)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Precompiled headers (MESHSEQ_PCH): parsing the standard library, fmt and
# GoogleTest is most of a test file's compilation (docs/DECISIONS.md "Build
# and test time"). The libraries precompile what nearly all their files include; every test
# binary reuses one precompiled header (meshseq_test_pch, in
# src/meshseq/CMakeLists.txt), so its flags must match the tests' (they do:
# the tests' own definitions are only string macros the header never sees).
if(EMSCRIPTEN)
  set(MESHSEQ_PCH OFF)  # the WASM decoder: a few files, not worth the risk
endif()
set(MESHSEQ_PCH_HEADERS <algorithm> <array> <cstdint> <cstring> <functional> <memory> <mutex>
    <span> <string> <string_view> <vector> <fmt/format.h>)

# meshseq_add_test(NAME SOURCES... LIBS ... [LIST_AT_TEST_TIME]): one
# GoogleTest binary per component, registered with ctest test by test.
# LIST_AT_TEST_TIME lists its tests when ctest runs rather than after the
# build (tests made from data files: a file added is a test without a rebuild).
function(meshseq_add_test name)
  if(NOT MESHSEQ_BUILD_TESTS OR MESHSEQ_DECODER_ONLY)
    return()
  endif()
  cmake_parse_arguments(ARG "LIST_AT_TEST_TIME" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} meshseq_testing GTest::gtest_main)
  if(MESHSEQ_PCH)
    target_precompile_headers(${name} REUSE_FROM meshseq_test_pch)
  endif()
  # Tests that run the CLI need it built (testing.cpp knows its path).
  if(MESHSEQ_BUILD_TOOLS)
    add_dependencies(${name} meshseq)
  endif()
  if(ARG_LIST_AT_TEST_TIME)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# Real data lives outside the repository; tests skip where it is absent.
set(MESHSEQ_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the real test sequences")

add_subdirectory(src/meshseq)
if(NOT MESHSEQ_DECODER_ONLY)
  if(MESHSEQ_BUILD_TOOLS)
    add_subdirectory(tools)
  endif()
  if(MESHSEQ_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
  # The fuzz targets: libFuzzer executables with MESHSEQ_FUZZ, and in every
  # build the test that replays their committed inputs.
  if(MESHSEQ_FUZZ OR MESHSEQ_BUILD_TESTS)
    add_subdirectory(fuzz)
  endif()
  # The golden files of every format version and their test (testdata/README.md).
  if(MESHSEQ_BUILD_TESTS AND MESHSEQ_BUILD_TOOLS)
    add_subdirectory(testdata)
  endif()
  # Every tracked C++ file formatted with .clang-format (skipped, exit 77,
  # where clang-format is missing).
  if(MESHSEQ_BUILD_TESTS)
    add_test(NAME clang_format COMMAND ${CMAKE_SOURCE_DIR}/scripts/check_format.sh)
    set_tests_properties(clang_format PROPERTIES SKIP_RETURN_CODE 77)
  endif()
  # The Python module (python/), built into build/python/.
  add_subdirectory(python)
endif()
# cmake --install: headers, libraries, CMake package, pkg-config files (and
# the tool, the viewer and the Python module from their folders); the test
# that builds examples/ against an installed prefix.
include(cmake/install.cmake)
