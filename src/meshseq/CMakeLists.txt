# Two libraries:
#   meshseq_dec  what a decoder needs (container, entropy decoding, inverse
#                transform, connectivity decoding) and nothing else: this is
#                what the WASM build compiles.
#   meshseq_lib  everything: readers and writers, metrics, the encoder.
# Each stage folder adds its own sources and tests (see its CMakeLists.txt).
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)

add_library(meshseq_dec STATIC)
# include/: the public header (meshseq/meshseq.h), part of both libraries.
target_include_directories(meshseq_dec PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/src)
# The compiled fmt: header-only fmt compiles its implementation again in
# every file that formats (docs/DECISIONS.md "Build and test time"). The WASM
# build's fmt::fmt is header-only (web/wasm/fmt).
target_link_libraries(meshseq_dec PUBLIC fmt::fmt Threads::Threads)
if(MESHSEQ_PCH)
  target_precompile_headers(meshseq_dec PRIVATE ${MESHSEQ_PCH_HEADERS})
endif()

if(NOT MESHSEQ_DECODER_ONLY)
  find_package(TinyGLTF REQUIRED)
  find_package(nlohmann_json REQUIRED)
  # EXT_meshopt_compression (the glTF reader and the basis writer) and the
  # basis coder's eigendecomposition.
  find_package(meshoptimizer REQUIRED)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  add_library(meshseq_lib STATIC)
  set_target_properties(meshseq_lib PROPERTIES OUTPUT_NAME meshseq)
  target_link_libraries(meshseq_lib PUBLIC meshseq_dec PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json
                        meshoptimizer::meshoptimizer Eigen3::Eigen)
  if(MESHSEQ_PCH)
    target_precompile_headers(meshseq_lib PRIVATE ${MESHSEQ_PCH_HEADERS})
  endif()

  # Helpers shared by the tests (temporary folders, data location, tiny meshes).
  if(MESHSEQ_BUILD_TESTS)
    add_library(meshseq_testing STATIC testing/testing.cpp)
    target_link_libraries(meshseq_testing PUBLIC meshseq_lib GTest::gtest)
    # Defaults for the environment variables MESHSEQ_DATA_DIR and
    # MESHSEQ_BINARY (which override them).
    target_compile_definitions(meshseq_testing PRIVATE
      "MESHSEQ_DEFAULT_DATA_DIR=\"${MESHSEQ_DATA_DIR}\""
      "MESHSEQ_DEFAULT_BINARY=\"${CMAKE_BINARY_DIR}/tools/meshseq\"")
    if(MESHSEQ_PCH)
      # The precompiled header every test binary reuses (meshseq_add_test).
      add_library(meshseq_test_pch OBJECT testing/pch.cpp)
      target_link_libraries(meshseq_test_pch PRIVATE meshseq_lib GTest::gtest_main)
      target_precompile_headers(meshseq_test_pch PRIVATE ${MESHSEQ_PCH_HEADERS} <gtest/gtest.h>)
    endif()
  endif()
endif()

add_subdirectory(core)
add_subdirectory(entropy)
add_subdirectory(connectivity)
add_subdirectory(codec)
if(NOT MESHSEQ_DECODER_ONLY)
  add_subdirectory(io)
  add_subdirectory(basis)
  add_subdirectory(metrics)
  add_subdirectory(sample)
endif()
