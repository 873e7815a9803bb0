#include "meshseq/core/huge_pages.h"

#include <cstdint>
#include <cstdlib>

#if defined(__linux__) && !defined(__EMSCRIPTEN__)
#include <sys/mman.h>
#endif

namespace meshseq::detail {

#if defined(__linux__) && !defined(__EMSCRIPTEN__) && defined(MADV_HUGEPAGE)
namespace {
constexpr size_t kHuge = size_t{2} << 20;
// Below this a buffer takes small pages. From it on, one 2 MB page costs
// less than its 4 KB faults: on the VM this was measured on, a fault of a
// 4 KB page costs about 8 us (2 ms per MB) and one of a 2 MB page about
// 0.1 ms (docs/DECISIONS.md "Memory: huge pages").
constexpr size_t kHugeFrom = size_t{1} << 18;
}  // namespace

// Mapped directly (not through malloc): a buffer freed goes back to the
// system at once, so a process's peak is what it holds, not what malloc's
// heap kept of earlier buffers (glibc raises its mmap threshold after such a
// free and serves the next big blocks from the heap).
void* huge_alloc(size_t bytes) {
  if (bytes < kHugeFrom) return std::malloc(bytes == 0 ? 1 : bytes);
  if (bytes > static_cast<size_t>(-1) - 2 * kHuge) return nullptr;
  const size_t rounded = (bytes + kHuge - 1) & ~(kHuge - 1);
  // kHuge more than needed, to cut a kHuge-aligned range out of it.
  void* m = mmap(nullptr, rounded + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) return nullptr;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(m);
  const uintptr_t aligned = (begin + kHuge - 1) & ~(uintptr_t{kHuge} - 1);
  if (aligned > begin) munmap(m, aligned - begin);
  if (const uintptr_t end = aligned + rounded; end < begin + rounded + kHuge) {
    munmap(reinterpret_cast<void*>(end), begin + rounded + kHuge - end);
  }
  void* p = reinterpret_cast<void*>(aligned);
  // Advice only: a kernel without THP refuses it and nothing changes.
  (void)madvise(p, rounded, MADV_HUGEPAGE);
  return p;
}

void huge_free(void* p, size_t bytes) noexcept {
  if (!p) return;
  if (bytes < kHugeFrom) return std::free(p);
  munmap(p, (bytes + kHuge - 1) & ~(kHuge - 1));
}
#else
void* huge_alloc(size_t bytes) { return std::malloc(bytes == 0 ? 1 : bytes); }
void huge_free(void* p, size_t) noexcept { std::free(p); }
#endif

}  // namespace meshseq::detail
