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
// Below this a buffer takes small pages (rounding it up to 2 MB would cost
// more memory than the faults it saves).
constexpr size_t kHugeFrom = size_t{1} << 20;
}  // namespace

void* huge_alloc(size_t bytes) {
  if (bytes < kHugeFrom) return std::malloc(bytes == 0 ? 1 : bytes);
  if (bytes > static_cast<size_t>(-1) - kHuge) return nullptr;
  const size_t rounded = (bytes + kHuge - 1) & ~(kHuge - 1);
  void* p = std::aligned_alloc(kHuge, rounded);
  // Advice only: a kernel without THP refuses it and nothing changes.
  if (p) (void)madvise(p, rounded, MADV_HUGEPAGE);
  return p;
}
#else
void* huge_alloc(size_t bytes) { return std::malloc(bytes == 0 ? 1 : bytes); }
#endif

void huge_free(void* p) noexcept { std::free(p); }

}  // namespace meshseq::detail
