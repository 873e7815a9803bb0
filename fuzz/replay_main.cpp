// fuzz_replay TARGET FILE...: runs one fuzz target on the given inputs
// without libFuzzer (any compiler), for triage: a violated invariant aborts
// after naming the file.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "fuzz_targets.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s TARGET FILE...\ntargets:", argv[0]);
    for (const auto& t : meshseq::fuzz::all_targets()) std::fprintf(stderr, " %s", t.name);
    std::fprintf(stderr, "\n");
    return 2;
  }
  for (const auto& t : meshseq::fuzz::all_targets()) {
    if (std::strcmp(t.name, argv[1]) != 0) continue;
    for (int i = 2; i < argc; ++i) {
      std::ifstream in(argv[i], std::ios::binary);
      if (!in) {
        std::fprintf(stderr, "%s: cannot open\n", argv[i]);
        return 1;
      }
      const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      std::fprintf(stderr, "%s\n", argv[i]);
      t.run(bytes.data(), bytes.size());
    }
    return 0;
  }
  std::fprintf(stderr, "unknown target %s\n", argv[1]);
  return 2;
}
