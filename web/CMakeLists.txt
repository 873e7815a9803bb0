# The web viewer (web/): the WASM decoder's build and the web tests.
# Included from tools/CMakeLists.txt (it needs the meshseq target).

# `meshseq view` finds the viewer in the source tree unless told otherwise.
target_compile_definitions(meshseq PRIVATE "MESHSEQ_SOURCE_WEB_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}\"")

# MESHSEQ_BUILD_WASM: AUTO (default) builds the WASM decoder into web/dist
# with the native build when emcc is installed (not in sanitizer or fuzz
# builds); ON requires emcc; OFF never builds it.
set(MESHSEQ_BUILD_WASM AUTO CACHE STRING "Build the WASM decoder into web/dist: AUTO, ON or OFF")
find_program(MESHSEQ_EMCC emcc)
set(_wasm OFF)
if(MESHSEQ_BUILD_WASM STREQUAL "ON")
  if(NOT MESHSEQ_EMCC)
    message(FATAL_ERROR "MESHSEQ_BUILD_WASM=ON but emcc was not found (apt-get install emscripten)")
  endif()
  set(_wasm ON)
elseif(MESHSEQ_BUILD_WASM STREQUAL "AUTO" AND MESHSEQ_EMCC AND NOT MESHSEQ_SANITIZE AND NOT MESHSEQ_FUZZ)
  set(_wasm ON)
endif()
if(_wasm)
  # scripts/build_wasm.sh is incremental (its own CMake build in wasm/), so
  # this target always runs and does nothing when nothing changed. One job:
  # it runs beside the native compilation.
  add_custom_target(meshseq_wasm ALL
    COMMAND ${CMAKE_COMMAND} -E env --unset=MAKEFLAGS --unset=MFLAGS MESHSEQ_WASM_BUILD_DIR=${CMAKE_BINARY_DIR}/wasm MESHSEQ_WASM_JOBS=1
            ${CMAKE_SOURCE_DIR}/scripts/build_wasm.sh
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    COMMENT "WASM decoder (scripts/build_wasm.sh -> web/dist)"
    VERBATIM)
endif()

# cmake --install: the viewer in share/meshseq/viewer, where the installed
# `meshseq view` looks first (<prefix>/bin/../share/meshseq/viewer): the
# page and its scripts, the three.js loader (three/) and its example page
# (examples/), the WASM decoder (dist/ and its threaded variant dist/mt/, from
# scripts/build_wasm.sh), and the
# part of three.js the viewer imports (from web/node_modules, npm ci). The
# built parts are installed when they are there (else `meshseq view` says
# what is missing); examples/test_install.sh checks that every import of the
# installed scripts resolves inside the installed tree.
set(MESHSEQ_VIEWER_DIR ${CMAKE_INSTALL_DATADIR}/meshseq/viewer)
install(FILES index.html viewer.js msq.js metrics.js reference.js style.css DESTINATION ${MESHSEQ_VIEWER_DIR})
install(FILES three/MSQLoader.js three/MSQPlayer.js three/MSQWorker.js three/README.md three/package.json
        DESTINATION ${MESHSEQ_VIEWER_DIR}/three)
install(FILES examples/index.html DESTINATION ${MESHSEQ_VIEWER_DIR}/examples)
install(FILES dist/msq_wasm.js dist/msq_wasm.wasm DESTINATION ${MESHSEQ_VIEWER_DIR}/dist OPTIONAL)
install(FILES dist/mt/msq_wasm_mt.mjs dist/mt/msq_wasm_mt.worker.js dist/mt/msq_wasm_mt.wasm dist/mt/package.json
        DESTINATION ${MESHSEQ_VIEWER_DIR}/dist/mt OPTIONAL)
set(_three_files LICENSE package.json build/three.module.js build/three.core.js
    examples/jsm/controls/OrbitControls.js examples/jsm/loaders/GLTFLoader.js
    examples/jsm/utils/BufferGeometryUtils.js examples/jsm/utils/SkeletonUtils.js)
foreach(f ${_three_files})
  get_filename_component(_dir ${f} DIRECTORY)
  install(FILES node_modules/three/${f} DESTINATION ${MESHSEQ_VIEWER_DIR}/node_modules/three/${_dir} OPTIONAL)
endforeach()

# Native decode throughput, measured as bench/node_decode.mjs measures WASM
# (bench/run.sh compares them).
if(MESHSEQ_BUILD_BENCH)
  add_executable(msq_decode_bench bench/native_decode.cpp)
  target_link_libraries(msq_decode_bench PRIVATE meshseq_dec)
endif()

if(NOT MESHSEQ_BUILD_TESTS)
  return()
endif()
# tools/view_test.cpp starts the CLI itself (it reads its output as it runs).
if(TARGET view_test)
  target_compile_definitions(view_test PRIVATE "MESHSEQ_TEST_BINARY=\"${CMAKE_BINARY_DIR}/tools/meshseq\"")
endif()
# web/test/run.sh skips (exit 77, with the reason) where node, the WASM
# build, node_modules or chromium are missing.
set(_web_env
  "MESHSEQ_BINARY=${CMAKE_BINARY_DIR}/tools/meshseq"
  "MESHSEQ_DATA_DIR=${MESHSEQ_DATA_DIR}"
  "MESHSEQ_WEB_TEST_DIR=${CMAKE_BINARY_DIR}/web-test")
add_test(NAME web_prepare COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/run.sh prepare)
add_test(NAME web_wasm_decoder COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/run.sh node)
add_test(NAME web_browser COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/run.sh browser)
# The three.js loader (web/three): its player in Node, its example page in Chromium.
add_test(NAME web_player COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/run.sh player)
add_test(NAME web_loader COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/run.sh loader)
# three.js playing meshseq's glTF basis files, and the Khronos validator on
# them (no WASM, no web_data fixture).
add_test(NAME web_gltf_playback COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/run.sh gltf)
add_test(NAME web_gltf_validator COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/run.sh validate)
set(_web_tests web_wasm_decoder web_browser web_player web_loader)
set_tests_properties(web_prepare PROPERTIES FIXTURES_SETUP web_data)
set_tests_properties(${_web_tests} PROPERTIES FIXTURES_REQUIRED web_data)
set_tests_properties(web_prepare ${_web_tests} web_gltf_playback web_gltf_validator PROPERTIES
  ENVIRONMENT "${_web_env}" SKIP_RETURN_CODE 77 TIMEOUT 300)
# The browser tests and the throughput figures want a quiet machine.
set_tests_properties(web_browser web_loader web_gltf_playback PROPERTIES RUN_SERIAL TRUE)
