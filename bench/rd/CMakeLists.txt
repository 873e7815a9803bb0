# Rate-distortion benchmark: the baseline coders as one tool, and a
# test that runs the whole benchmark command on a tiny generated sequence.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(draco REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_executable(rd_baselines
  rd_baselines.cpp
  rd_common.cpp
  tg_static.cpp
  pca_coder.cpp
  draco_coder.cpp
)
# Draco carries (and exports) its own, other version of tinygltf. If libdraco
# came first in the link order, meshseq's glTF reader would bind to Draco's
# tinygltf and crash reading any .glb; so Debian's tinygltf goes before it.
# (Static libdraco.a is worse: its tinygltf object is pulled in to satisfy
# libtinygltf's stb symbols and then overrides the shared library.) The
# smoke test reads a .glb with every coder of this tool.
find_package(TinyGLTF REQUIRED)
target_link_libraries(rd_baselines PRIVATE meshseq_lib TinyGLTF::TinyGLTF Eigen3::Eigen draco::draco CLI11::CLI11
                      nlohmann_json::nlohmann_json)

# The benchmark command end to end on a tiny sequence, into a temporary
# folder (never the real BENCHMARKS.md). Needs the meshseq CLI.
if(MESHSEQ_BUILD_TESTS AND MESHSEQ_BUILD_TOOLS)
  add_test(NAME rd_benchmark_smoke
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rd_smoke_test.sh
                   ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(rd_benchmark_smoke PROPERTIES TIMEOUT 120)
endif()
