find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
add_executable(meshseq
  main.cpp
  cli_common.cpp
  cmd_convert.cpp
  cmd_info.cpp
  cmd_eval.cpp
  cmd_encode.cpp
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
# The web viewer and the WASM decoder (their build and tests; web/CMakeLists.txt).
add_subdirectory(${CMAKE_SOURCE_DIR}/web ${CMAKE_BINARY_DIR}/web)
