# fmt for the WASM build: the host's header-only fmt, copied into the build
# tree at configure time (see ../toolchain.cmake). MESHSEQ_FMT_INCLUDE_DIR
# names the folder that holds fmt/ (default /usr/include, Debian's libfmt-dev).
set(MESHSEQ_FMT_INCLUDE_DIR /usr/include CACHE PATH "Folder holding the host's fmt/ headers")
if(NOT EXISTS "${MESHSEQ_FMT_INCLUDE_DIR}/fmt/format.h")
  message(FATAL_ERROR "fmt headers not found in ${MESHSEQ_FMT_INCLUDE_DIR}/fmt (apt-get install libfmt-dev)")
endif()
set(_fmt_copy "${CMAKE_BINARY_DIR}/fmt-include")
file(COPY "${MESHSEQ_FMT_INCLUDE_DIR}/fmt" DESTINATION "${_fmt_copy}")
# Both of fmt's targets are header-only here (there is no compiled libfmt for
# WASM); natively meshseq links the compiled fmt::fmt.
foreach(_fmt_target fmt::fmt-header-only fmt::fmt)
  if(NOT TARGET ${_fmt_target})
    add_library(${_fmt_target} INTERFACE IMPORTED)
    set_target_properties(${_fmt_target} PROPERTIES
      INTERFACE_COMPILE_DEFINITIONS "FMT_HEADER_ONLY=1"
      INTERFACE_INCLUDE_DIRECTORIES "${_fmt_copy}")
  endif()
endforeach()
set(fmt_FOUND TRUE)
