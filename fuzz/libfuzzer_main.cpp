// The libFuzzer entry point of one target; CMake builds one executable per
// target with MESHSEQ_FUZZ_ENTRY naming it (fuzz_targets.h).
#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { return MESHSEQ_FUZZ_ENTRY(data, size); }
