# Shared by encoder and decoder (and the WASM decoder).
target_sources(meshseq_dec PRIVATE
  gof_layout.cpp
  lifting.cpp
  compensation.cpp
  paper_coefficient_coder.cpp
  coding_graph.cpp
  spatial_coder.cpp
  format/container.cpp
  format/gof_chunk.cpp
  format/model_chunk.cpp
  format/window_chunk.cpp
  trajectory_klt.cpp
  window_decoder.cpp
  quantization.cpp
  gof_coder.cpp
  reconstruction.cpp
  decode_pipeline.cpp
  decoder.cpp
)
# Encoder only.
if(NOT MESHSEQ_DECODER_ONLY)
  target_sources(meshseq_lib PRIVATE
    compensation_encoder.cpp spatial_quantizer.cpp rate/rd_model.cpp rate/allocation.cpp rate/rate_controller.cpp gof_encoder.cpp encoder_input.cpp
    klt_encoder.cpp encoder.cpp)
  # The KLT encoder's large products compiled for AVX2 + FMA as well, taken at
  # run time where the CPU has both (klt_products.h). x86-64 only. An object
  # library of its own: its flags are this file's alone, and the test below
  # reads its symbols.
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND NOT EMSCRIPTEN)
    add_library(meshseq_klt_avx2 OBJECT klt_products_avx2.cpp)
    target_compile_options(meshseq_klt_avx2 PRIVATE -mavx2 -mfma)
    target_include_directories(meshseq_klt_avx2 PRIVATE ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(meshseq_klt_avx2 PRIVATE Eigen3::Eigen)
    set_target_properties(meshseq_klt_avx2 PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_sources(meshseq_lib PRIVATE $<TARGET_OBJECTS:meshseq_klt_avx2>)
    target_compile_definitions(meshseq_lib PRIVATE MESHSEQ_KLT_AVX2=1)
    # Nothing but Eigen (renamed) and its three functions defined there: an
    # inline or template function of the standard library compiled for AVX2
    # could be the copy the linker keeps for the whole program. Checked on
    # the optimized builds that ship; the sanitizer and fuzz builds (clang,
    # less inlining) also define std::bad_alloc's constructor there, a
    # trivial one, and they are test builds.
    if(MESHSEQ_BUILD_TESTS AND NOT MESHSEQ_SANITIZE AND NOT MESHSEQ_FUZZ)
      add_test(NAME klt_avx2_object_symbols
               COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_avx2_symbols.sh $<TARGET_OBJECTS:meshseq_klt_avx2>)
    endif()
  endif()
endif()
meshseq_add_test(codec_test SOURCES lifting_test.cpp codec_test.cpp rate/rd_model_test.cpp rate/rate_control_test.cpp
  codec_real_data_test.cpp robustness_test.cpp spatial_coder_test.cpp model_report_test.cpp klt_encoder_test.cpp
  LIBS meshseq_lib Eigen3::Eigen)
meshseq_add_test(api_test SOURCES api_test.cpp LIBS meshseq_lib)
# The public header compiles alone: only include/ on the path, no fmt, no src/.
if(MESHSEQ_BUILD_TESTS AND NOT MESHSEQ_DECODER_ONLY)
  add_library(meshseq_public_header_check OBJECT public_header_check.cpp)
  target_include_directories(meshseq_public_header_check PRIVATE ${CMAKE_SOURCE_DIR}/include)
endif()
