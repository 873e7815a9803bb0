#include <cstdio>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "cli.h"

namespace meshseq::cli {

void keep_freed_memory() {
#if defined(__GLIBC__)
  // Both set: setting either one turns off glibc's dynamic threshold, and
  // the other's default then gives the memory back as before.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
}

int report(const Status& status) {
  if (status.ok()) return kExitOk;
  std::fprintf(stderr, "meshseq: %s\n", status.message().c_str());
  return kExitFailure;
}

int usage_error(const std::string& message) {
  std::fprintf(stderr, "meshseq: %s (see meshseq --help)\n", message.c_str());
  return kExitUsage;
}

}  // namespace meshseq::cli
