# Two libraries, installed with the public headers (cmake/install.cmake):
#   meshseq_dec  (libmeshseq_decoder, meshseq::decoder) what a decoder needs
#                (container, entropy decoding, inverse transform,
#                connectivity decoding, the C API's decoder) and nothing
#                else: this is what the WASM build compiles.
#   meshseq_lib  (libmeshseq, meshseq::meshseq) everything: readers and
#                writers, metrics, the encoder.
# Static by default; -DBUILD_SHARED_LIBS=ON builds them shared (SOVERSION 0).
# Each stage folder adds its own sources and tests (see its CMakeLists.txt).
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)

add_library(meshseq_dec)
add_library(meshseq::decoder ALIAS meshseq_dec)
set_target_properties(meshseq_dec PROPERTIES OUTPUT_NAME meshseq_decoder EXPORT_NAME decoder)
# include/: the public headers (meshseq/meshseq.h, meshseq/meshseq_c.h), and
# the generated meshseq/version.h; src/: the internal headers, for the
# library's own tests and tools only (never installed).
target_include_directories(meshseq_dec PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The compiled fmt: header-only fmt costs every file that formats about 3.5 s
# of compilation (its implementation compiled again each time; 70 files, a
# few minutes of CI). The WASM build's fmt::fmt is header-only
# (web/wasm/fmt). The public headers use neither fmt nor threads: both are
# private to the installed libraries, public to the build tree's own users
# of the internal headers.
target_link_libraries(meshseq_dec PRIVATE fmt::fmt Threads::Threads
                      INTERFACE $<BUILD_INTERFACE:fmt::fmt> $<BUILD_INTERFACE:Threads::Threads>)
if(MESHSEQ_PCH)
  target_precompile_headers(meshseq_dec PRIVATE ${MESHSEQ_PCH_HEADERS})
endif()

if(NOT MESHSEQ_DECODER_ONLY)
  find_package(TinyGLTF REQUIRED)
  find_package(nlohmann_json REQUIRED)
  # EXT_meshopt_compression (the glTF reader and the basis writer) and the
  # basis coder's eigendecomposition (Eigen: header-only, nothing installed).
  find_package(meshoptimizer REQUIRED)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  add_library(meshseq_lib)
  add_library(meshseq::meshseq ALIAS meshseq_lib)
  set_target_properties(meshseq_lib PROPERTIES OUTPUT_NAME meshseq EXPORT_NAME meshseq)
  # nlohmann_json is header-only: nothing of it is installed or exported.
  target_link_libraries(meshseq_lib PUBLIC meshseq_dec PRIVATE fmt::fmt TinyGLTF::TinyGLTF meshoptimizer::meshoptimizer
                        $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:Eigen3::Eigen>)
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
add_subdirectory(api)

foreach(lib meshseq_dec meshseq_lib)
  if(TARGET ${lib})
    set_target_properties(${lib} PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
    # Position-independent so that the Python module (python/, a shared
    # object) can link the static libraries. Without semantic interposition
    # the compiler still inlines and calls the library's own functions
    # directly, as in a non-PIC build.
    if(NOT EMSCRIPTEN)
      set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
      target_compile_options(${lib} PRIVATE -fno-semantic-interposition)
    endif()
  endif()
endforeach()
