// Why an entropy-coded stream does not decode, and where. The decoders'
// loops return false and nothing more (they are the decoder's hot path); a
// stream that failed is decoded again with a diagnosing coder, which records
// the fault at the check that failed (fail()).
#pragma once

#include <cstdint>
#include <string>

namespace meshseq::codec {

struct StreamFault {
  std::string what;     // the check that failed
  int64_t frame = -1;   // index into the stream's frames; -1: at the stream's end
  int64_t vertex = -1;  // input vertex index (-1: none)
  int axis = -1;        // 0 x, 1 y, 2 z (-1: none)
};

// At a check that failed: the diagnosing coder records make()'s fault
// (evaluated for it alone); every coder returns false.
template <typename Coder, typename Make>
[[gnu::always_inline]] inline bool fail(Coder& coder, Make&& make) {
  if constexpr (Coder::kDiagnosing) coder.fault = make();
  return false;
}

// The fault of a range-coded stream whose symbols all decoded: it read past
// its end, or left bytes after its last symbol.
template <typename RangeDecoder>
StreamFault end_fault(const RangeDecoder& dec, size_t size) {
  if (dec.overrun()) return {"it reads past its end (truncated)"};
  return {std::to_string(size - dec.position()) + " bytes left after its last symbol"};
}

}  // namespace meshseq::codec
