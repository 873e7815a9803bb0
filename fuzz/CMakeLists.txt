# Fuzz targets (fuzz_targets.h). The targets are a library built in every
# configuration: the test suite replays fuzz/regressions/ and fuzz/corpus/
# through them (fuzz_replay_test; fuzz_replay TARGET FILE... for triage), and
# fuzz_make_corpus writes the seeds.
# With MESHSEQ_FUZZ=ON (clang; the top-level CMakeLists.txt adds
# -fsanitize=fuzzer-no-link,address,undefined everywhere) each target also
# becomes a libFuzzer executable fuzz_<target>; scripts/fuzz.sh runs them.
add_library(meshseq_fuzz_targets STATIC
  fuzz_common.cpp
  msq_decoder_target.cpp
  entropy_target.cpp
  connectivity_target.cpp
  readers_target.cpp
  roundtrip_target.cpp
  c_api_target.cpp
)
target_include_directories(meshseq_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(meshseq_fuzz_targets PUBLIC meshseq_lib)

add_executable(fuzz_make_corpus make_corpus.cpp)
target_link_libraries(fuzz_make_corpus PRIVATE meshseq_lib)
add_executable(fuzz_replay replay_main.cpp)
target_link_libraries(fuzz_replay PRIVATE meshseq_fuzz_targets)

meshseq_add_test(fuzz_replay_test SOURCES replay_test.cpp LIBS meshseq_fuzz_targets)
if(TARGET fuzz_replay_test)
  target_compile_definitions(fuzz_replay_test PRIVATE "MESHSEQ_FUZZ_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}\"")
endif()

if(MESHSEQ_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MESHSEQ_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  foreach(target msq_decoder entropy connectivity pc2_reader mdd_reader obj_reader gltf_reader roundtrip c_api)
    add_executable(fuzz_${target} libfuzzer_main.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE MESHSEQ_FUZZ_ENTRY=meshseq::fuzz::${target})
    target_link_libraries(fuzz_${target} PRIVATE meshseq_fuzz_targets)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
