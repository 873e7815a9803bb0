// Large buffers that a fresh process fills once per GOF (the quantized
// values and the frames of a GOF, 1-10 MB): on Linux they are placed on 2 MB
// boundaries and transparent huge pages are asked for before the first
// write, so that filling 4 MB costs two page faults instead of a thousand: a
// short decode is mostly first touches of fresh memory (docs/DECISIONS.md
// "Memory: huge pages" has the measurements). Where THP is off ("never") or
// there is no such advice (WASM, other systems), these are plain
// allocations.
#pragma once

#include <cstddef>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace meshseq {

namespace detail {
// At least `bytes` (rounded up to 2 MB at and above kHugeFrom), aligned and
// advised; null when out of memory. Released with huge_free(), given the
// same `bytes`.
void* huge_alloc(size_t bytes);
void huge_free(void* p, size_t bytes) noexcept;
}  // namespace detail

template <typename T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U>&) {}  // NOLINT: converting, as allocators are
  T* allocate(size_t n) {
    if (n > static_cast<size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    void* p = detail::huge_alloc(n * sizeof(T));
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) noexcept { detail::huge_free(p, n * sizeof(T)); }
  template <typename U>
  bool operator==(const HugePageAllocator<U>&) const {
    return true;
  }
};

template <typename T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

// The same, for buffers that are written in full before they are read:
// resize() leaves new elements uninitialized (no pass over fresh memory
// that the first write would make anyway).
template <typename T>
struct UninitializedHugePageAllocator : HugePageAllocator<T> {
  static_assert(std::is_trivially_default_constructible_v<T>);
  template <typename U>
  struct rebind {
    using other = UninitializedHugePageAllocator<U>;
  };
  UninitializedHugePageAllocator() = default;
  template <typename U>
  UninitializedHugePageAllocator(const UninitializedHugePageAllocator<U>&) {}  // NOLINT: converting
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

template <typename T>
using HugeBuffer = std::vector<T, UninitializedHugePageAllocator<T>>;

}  // namespace meshseq
