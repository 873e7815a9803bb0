find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
add_executable(meshseq
  main.cpp
  cli_common.cpp
  cmd_convert.cpp
  cmd_info.cpp
  cmd_eval.cpp
  cmd_encode.cpp
  cmd_encode_gltf.cpp
  cmd_decode.cpp
  cmd_demo.cpp
  cmd_view.cpp
  static_server.cpp
  report.cpp
)
target_link_libraries(meshseq PRIVATE meshseq_lib CLI11::CLI11 nlohmann_json::nlohmann_json)
# One translation unit: CLI11 is header-only and its App is compiled again in
# every file that uses it; compiled once, the tool builds in a fraction of
# the time (docs/DECISIONS.md "Build and test time").
set_target_properties(meshseq PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
install(TARGETS meshseq)
meshseq_add_test(cli_test SOURCES cli_test.cpp LIBS meshseq_lib nlohmann_json::nlohmann_json)
meshseq_add_test(view_test SOURCES view_test.cpp static_server.cpp LIBS meshseq_lib)
meshseq_add_test(encode_gltf_test SOURCES encode_gltf_test.cpp LIBS meshseq_lib nlohmann_json::nlohmann_json)
# The web viewer and the WASM decoder (their build and tests; web/CMakeLists.txt).
add_subdirectory(${CMAKE_SOURCE_DIR}/web ${CMAKE_BINARY_DIR}/web)
# Blender's glTF importer on the --gltf-compression none file (skips where
# blender is not installed; tools/blender/blender_test.sh).
if(MESHSEQ_BUILD_TESTS)
  add_test(NAME blender_gltf_import
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender/blender_test.sh ${CMAKE_BINARY_DIR}/tools/meshseq
                   ${CMAKE_BINARY_DIR}/blender-test)
  set_tests_properties(blender_gltf_import PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
