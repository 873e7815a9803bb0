# The public API's own code: the C API (meshseq/meshseq_c.h; its decoder in
# the decoder-only library, for the WASM module too) and the reading, writing
# and metrics of meshseq/meshseq.h over io/ and metrics/.
target_sources(meshseq_dec PRIVATE c_api.cpp)
if(NOT MESHSEQ_DECODER_ONLY)
  target_sources(meshseq_lib PRIVATE c_api_encode.cpp sequence_io.cpp)
endif()
meshseq_add_test(library_api_test SOURCES sequence_io_test.cpp c_api_test.cpp LIBS meshseq_lib)
