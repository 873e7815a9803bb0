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
