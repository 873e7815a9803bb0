// Compiled only to build the precompiled header the tests reuse
// (src/meshseq/CMakeLists.txt, meshseq_test_pch).
