# Sources of this stage are added here (target_sources on meshseq_dec or meshseq_lib).
target_sources(meshseq_lib PRIVATE
  formats.cpp
  msq.cpp
  obj.cpp
  obj_sequence.cpp
  pc2.cpp
  mdd.cpp
  gltf.cpp
  gltf_document.cpp
  gltf_exact.cpp
  gltf_meshopt.cpp
  gltf_morph_writer.cpp
)
# Library-level tests of every reader and writer, and the CLI tests of the
# commands built on them (convert, info, eval: they run MESHSEQ_BINARY).
meshseq_add_test(io_test
  SOURCES obj_test.cpp point_cache_test.cpp obj_sequence_test.cpp gltf_test.cpp gltf_morph_test.cpp formats_test.cpp
          real_data_test.cpp
  LIBS meshseq_lib)
meshseq_add_test(io_cli_test SOURCES io_cli_test.cpp LIBS meshseq_lib)
if(TARGET io_test)
  target_link_libraries(io_test PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json meshoptimizer::meshoptimizer)
endif()
