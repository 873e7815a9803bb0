# The golden files (README.md): golden_input writes the small generated inputs
# make_golden.sh encodes; golden_test decodes every testdata/v<N>/*.msq with
# the CLI and compares with its stored output.
find_package(nlohmann_json REQUIRED)
add_executable(golden_input make_golden_input.cpp)
target_link_libraries(golden_input PRIVATE meshseq_testing)

meshseq_add_test(golden_test LIST_AT_TEST_TIME SOURCES golden_test.cpp LIBS meshseq_lib nlohmann_json::nlohmann_json)
if(TARGET golden_test)
  target_compile_definitions(golden_test PRIVATE "MESHSEQ_TESTDATA_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}\"")
endif()
