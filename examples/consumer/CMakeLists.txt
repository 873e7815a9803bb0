# A program built on an installed meshseq, as a user's project would be:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/usr/local
#   cmake --build build-consumer && build-consumer/roundtrip
# (README.md "Using the library"; examples/test_install.sh builds it in the
# test suite, and with pkg-config too).
cmake_minimum_required(VERSION 3.20)
project(meshseq_consumer LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_C_STANDARD 99)

find_package(meshseq 0.1 CONFIG REQUIRED)

# The C++ API: encode, decode GOF by GOF, the metrics, read/write files.
add_executable(roundtrip roundtrip.cpp)
target_link_libraries(roundtrip PRIVATE meshseq::meshseq)
# The C API, from C: encode, decode, damaged input.
add_executable(roundtrip_c roundtrip_c.c)
target_link_libraries(roundtrip_c PRIVATE meshseq::meshseq m)  # m: its own sinf, cosf
# A decoder alone, linked to the decoder-only library.
add_executable(decode_only decode_only.c)
target_link_libraries(decode_only PRIVATE meshseq::decoder)
