# Research probes (not part of the codec, not built by default): see
# docs/DECISIONS.md for what each measured.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
add_executable(klt_probe klt_probe.cpp klt_quantizer.cpp)
target_link_libraries(klt_probe PRIVATE meshseq_lib Eigen3::Eigen CLI11::CLI11)
add_executable(motion_probe motion_probe.cpp)
target_link_libraries(motion_probe PRIVATE meshseq_lib Eigen3::Eigen CLI11::CLI11)
add_executable(klt_synthesis klt_synthesis.cpp)
