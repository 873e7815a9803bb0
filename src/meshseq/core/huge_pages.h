// Large buffers that a fresh process fills once (the decoder's GOF of
// frames and of quantized values): on Linux, transparent huge pages are
// asked for before the first write, so that filling 4 MB costs two page
// faults instead of a thousand (under a hypervisor a fault costs about a
// microsecond). Measured on samba (175 frames x 9971 vertices, 2 cores):
// `meshseq decode` to PC2 105 -> 90 ms, page faults 5800 -> 3000. Where THP
// is off ("never") or the platform has none (WASM), nothing changes.
#pragma once

#include <cstddef>
#include <vector>

namespace meshseq {

// Advises huge pages for the 2 MB-aligned part of [p, p + bytes).
void advise_huge_pages(void* p, size_t bytes);

// Gives `v` capacity for n elements, advised as above when a new block is
// needed (and not yet touched: its old elements are dropped, so call it
// before assign() or resize(), never on values still wanted).
template <typename T>
void reserve_huge(std::vector<T>& v, size_t n) {
  if (v.capacity() >= n) return;
  std::vector<T>().swap(v);
  v.reserve(n);
  advise_huge_pages(v.data(), n * sizeof(T));
}

}  // namespace meshseq
