find_package(benchmark REQUIRED)
add_executable(bench_entropy bench_entropy.cpp)
target_link_libraries(bench_entropy PRIVATE meshseq_lib benchmark::benchmark)
add_executable(bench_connectivity bench_connectivity.cpp)
target_link_libraries(bench_connectivity PRIVATE meshseq_lib benchmark::benchmark)
add_executable(bench_latency bench_latency.cpp)
target_link_libraries(bench_latency PRIVATE meshseq_lib)

# Rate-distortion benchmark against the paper's baselines (bench/rd).
add_subdirectory(rd)

# Research probes (bench/experiments), built on request only.
option(MESHSEQ_BUILD_EXPERIMENTS "Build the research probes in bench/experiments" OFF)
if(MESHSEQ_BUILD_EXPERIMENTS)
  add_subdirectory(experiments)
endif()
