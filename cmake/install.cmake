# What `cmake --install` puts under the prefix (README.md "Installing"):
#   bin/meshseq                                   the tool (tools/CMakeLists.txt)
#   include/meshseq/{meshseq.h,meshseq_c.h,version.h}  the public headers
#   lib/libmeshseq.a, lib/libmeshseq_decoder.a    (or .so.0 with BUILD_SHARED_LIBS)
#   lib/cmake/meshseq/                            find_package(meshseq CONFIG):
#                                                 meshseq::meshseq, meshseq::decoder
#   lib/pkgconfig/{meshseq,meshseq-decoder}.pc    pkg-config
#   share/meshseq/viewer/                         the web viewer (web/CMakeLists.txt)
#   lib/python3.X/.../meshseq/                    the Python module (python/CMakeLists.txt)
# Included from the top-level CMakeLists.txt; also registers the test that
# builds examples/consumer against an installed prefix.
if(MESHSEQ_DECODER_ONLY)
  return()  # the WASM build: nothing to install
endif()
include(CMakePackageConfigHelpers)

set(MESHSEQ_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/meshseq)
install(FILES ${CMAKE_SOURCE_DIR}/include/meshseq/meshseq.h ${CMAKE_SOURCE_DIR}/include/meshseq/meshseq_c.h
              ${CMAKE_BINARY_DIR}/include/meshseq/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/meshseq)
install(TARGETS meshseq_dec meshseq_lib EXPORT meshseqTargets
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT meshseqTargets NAMESPACE meshseq:: DESTINATION ${MESHSEQ_CMAKE_DIR})

# The dependencies a consumer links too: with static libraries every private
# one (fmt, TinyGLTF, meshoptimizer, threads); shared libraries carry their own.
if(BUILD_SHARED_LIBS)
  set(MESHSEQ_STATIC_LIBS 0)
  set(MESHSEQ_PC_LIBS "")
  set(MESHSEQ_PC_LIBS_PRIVATE "-lfmt -ltinygltf -lmeshoptimizer -pthread")
  set(MESHSEQ_PC_DEC_LIBS "")
  set(MESHSEQ_PC_DEC_LIBS_PRIVATE "-lfmt -pthread")
else()
  set(MESHSEQ_STATIC_LIBS 1)
  # -lstdc++ -lm: a C program links the C++ library too.
  set(MESHSEQ_PC_LIBS "-lfmt -ltinygltf -lmeshoptimizer -pthread -lstdc++ -lm")
  set(MESHSEQ_PC_LIBS_PRIVATE "")
  set(MESHSEQ_PC_DEC_LIBS "-lfmt -pthread -lstdc++ -lm")
  set(MESHSEQ_PC_DEC_LIBS_PRIVATE "")
endif()
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/meshseqConfig.cmake.in
  ${CMAKE_BINARY_DIR}/cmake/meshseqConfig.cmake INSTALL_DESTINATION ${MESHSEQ_CMAKE_DIR})
# 0.x: a new minor version may break the API.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/meshseqConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cmake/meshseqConfig.cmake ${CMAKE_BINARY_DIR}/cmake/meshseqConfigVersion.cmake
        DESTINATION ${MESHSEQ_CMAKE_DIR})

# pkg-config files that find the prefix from their own place (${pcfiledir}),
# so that a moved prefix still works.
file(RELATIVE_PATH MESHSEQ_PC_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" MESHSEQ_PC_PREFIX "${MESHSEQ_PC_PREFIX}")
foreach(pc meshseq meshseq-decoder)
  configure_file(${CMAKE_CURRENT_LIST_DIR}/${pc}.pc.in ${CMAKE_BINARY_DIR}/pkgconfig/${pc}.pc @ONLY)
  install(FILES ${CMAKE_BINARY_DIR}/pkgconfig/${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()

# examples/consumer built against a prefix installed inside the build tree,
# with find_package and with pkg-config (examples/test_install.sh). Not in
# the sanitizer or fuzz builds: their instrumented static libraries need the
# sanitizer runtime that a plain consumer does not link.
if(MESHSEQ_BUILD_TESTS AND MESHSEQ_BUILD_TOOLS AND NOT MESHSEQ_SANITIZE AND NOT MESHSEQ_FUZZ)
  add_test(NAME install_consumer
           COMMAND ${CMAKE_SOURCE_DIR}/examples/test_install.sh ${CMAKE_BINARY_DIR}
                   ${CMAKE_BINARY_DIR}/install-test)
  set_tests_properties(install_consumer PROPERTIES
    ENVIRONMENT "MESHSEQ_PYTHON_DIR=${MESHSEQ_PYTHON_INSTALL_DIR};MESHSEQ_PYTHON=${MESHSEQ_PYTHON_EXECUTABLE};MESHSEQ_LIBDIR=${CMAKE_INSTALL_LIBDIR}"
    SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
