# The Python module `meshseq` (python/README in README.md "Python"):
#   meshseq_py.cpp       pybind11 bindings of the public C++ API -> meshseq/_meshseq*.so
#   meshseq/__init__.py  the package (Decoder, Header, the metrics' shorthands)
# Built into build/python/meshseq/ (PYTHONPATH=build/python), installed by
# cmake --install into MESHSEQ_PYTHON_INSTALL_DIR, tested by tests/ (pytest).
#
# MESHSEQ_BUILD_PYTHON: AUTO (default) builds it when pybind11 and numpy are
# found for the interpreter, except in sanitizer and fuzz builds (a Python
# extension with ASan needs the runtime preloaded); ON requires them; OFF
# never builds it.
set(MESHSEQ_BUILD_PYTHON AUTO CACHE STRING "Build the Python module into build/python: AUTO, ON or OFF")
# Debian's interpreter by default: the one python3-numpy, python3-pybind11
# and python3-pytest are installed for (a python3 earlier on PATH, pyenv's
# for instance, may have none of them).
if(EXISTS /usr/bin/python3)
  set(_python_default /usr/bin/python3)
else()
  find_program(_python_default python3)
endif()
set(MESHSEQ_PYTHON_EXECUTABLE "${_python_default}" CACHE FILEPATH "Python interpreter the module is built for")

if(MESHSEQ_BUILD_PYTHON STREQUAL "OFF" OR
   (MESHSEQ_BUILD_PYTHON STREQUAL "AUTO" AND (MESHSEQ_SANITIZE OR MESHSEQ_FUZZ)))
  return()
endif()
set(_required)
if(MESHSEQ_BUILD_PYTHON STREQUAL "ON")
  set(_required REQUIRED)
endif()
set(Python3_EXECUTABLE "${MESHSEQ_PYTHON_EXECUTABLE}")
find_package(Python3 COMPONENTS Interpreter Development.Module ${_required})
if(Python3_FOUND)
  find_package(pybind11 CONFIG ${_required})
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE _numpy_missing
                  OUTPUT_QUIET ERROR_QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND OR _numpy_missing)
  if(_required)
    message(FATAL_ERROR "MESHSEQ_BUILD_PYTHON=ON but numpy is missing for ${Python3_EXECUTABLE} "
                        "(apt-get install python3-numpy; scripts/deps.sh installs it)")
  endif()
  message(STATUS "Python module not built: needs python3-dev, python3-pybind11 and python3-numpy "
                 "(scripts/deps.sh installs them)")
  return()
endif()

# Where cmake --install puts the package, relative to the prefix: the
# interpreter's own site-packages when it lies under the prefix (Debian's
# python3 and the default prefix /usr/local: lib/python3.X/dist-packages, on
# its sys.path), else the standard layout under the prefix
# (lib/python3.X/site-packages, for PYTHONPATH). An absolute path is taken
# as it is.
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                OUTPUT_VARIABLE _platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
execute_process(COMMAND ${Python3_EXECUTABLE} -c
                "import sysconfig; print(sysconfig.get_path('platlib', 'posix_prefix', vars={'platbase': ''}).lstrip('/'))"
                OUTPUT_VARIABLE _prefix_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
set(_python_dir "${_prefix_platlib}")
string(LENGTH "${CMAKE_INSTALL_PREFIX}/" _prefix_length)
string(SUBSTRING "${_platlib}" 0 ${_prefix_length} _platlib_head)
if(_platlib_head STREQUAL "${CMAKE_INSTALL_PREFIX}/")
  string(SUBSTRING "${_platlib}" ${_prefix_length} -1 _python_dir)
endif()
set(MESHSEQ_PYTHON_INSTALL_DIR "${_python_dir}" CACHE PATH
    "Where cmake --install puts the Python package (relative: under the prefix)")
# For the install test (cmake/install.cmake).
set(MESHSEQ_PYTHON_INSTALL_DIR "${MESHSEQ_PYTHON_INSTALL_DIR}" PARENT_SCOPE)

set(_out ${CMAKE_BINARY_DIR}/python/meshseq)
# NO_EXTRAS: no link-time optimization or stripping (build time; the work is
# in the library).
pybind11_add_module(meshseq_python MODULE NO_EXTRAS meshseq_py.cpp)
target_link_libraries(meshseq_python PRIVATE meshseq_lib)
set_target_properties(meshseq_python PROPERTIES
  OUTPUT_NAME _meshseq
  LIBRARY_OUTPUT_DIRECTORY ${_out}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
if(BUILD_SHARED_LIBS)
  # From <site-packages>/meshseq to the prefix's library folder.
  if(IS_ABSOLUTE "${MESHSEQ_PYTHON_INSTALL_DIR}")
    set_target_properties(meshseq_python PROPERTIES INSTALL_RPATH "${CMAKE_INSTALL_FULL_LIBDIR}")
  else()
    file(RELATIVE_PATH _lib_from_python /${MESHSEQ_PYTHON_INSTALL_DIR}/meshseq /${CMAKE_INSTALL_LIBDIR})
    set_target_properties(meshseq_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_lib_from_python}")
  endif()
endif()

# The package's Python files, copied beside the module.
set(_py_files meshseq/__init__.py)
set(_copied)
foreach(f ${_py_files})
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${CMAKE_BINARY_DIR}/python/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND _copied ${CMAKE_BINARY_DIR}/python/${f})
endforeach()
add_custom_target(meshseq_python_files ALL DEPENDS ${_copied})
add_dependencies(meshseq_python meshseq_python_files)

install(TARGETS meshseq_python LIBRARY DESTINATION ${MESHSEQ_PYTHON_INSTALL_DIR}/meshseq)
install(FILES ${_py_files} DESTINATION ${MESHSEQ_PYTHON_INSTALL_DIR}/meshseq)

if(MESHSEQ_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE _pytest_missing
                  OUTPUT_QUIET ERROR_QUIET)
  if(_pytest_missing)
    message(STATUS "Python tests not registered: pytest is missing (apt-get install python3-pytest)")
  else()
    # -p no:cacheprovider: nothing written into the source tree.
    add_test(NAME python_tests
             COMMAND ${Python3_EXECUTABLE} -m pytest -p no:cacheprovider -q -rs ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python_tests PROPERTIES
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MESHSEQ_DATA_DIR=${MESHSEQ_DATA_DIR};MESHSEQ_BINARY=${CMAKE_BINARY_DIR}/tools/meshseq;PYTHONDONTWRITEBYTECODE=1"
      TIMEOUT 600)
  endif()
endif()
