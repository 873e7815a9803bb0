// Helpers shared by the fuzz targets (fuzz/*_target.cpp): a reader of the
// fuzzer's bytes, the invariant check that turns a violated guarantee into a
// crash libFuzzer records, and temporary files for the readers that take a
// path.
//
// The targets are plain functions (fuzz_targets.h) so that the same code runs
// under libFuzzer (clang, MESHSEQ_FUZZ=ON) and in the regression test that
// replays fuzz/regressions/ and fuzz/corpus/ in every build, g++ included.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "meshseq/core/status.h"

namespace meshseq::fuzz {

// Aborts (a crash for libFuzzer, a failed test for the replay test) when an
// invariant of the library's guarantee does not hold.
[[noreturn]] inline void fail(const char* file, int line, const std::string& what) {
  std::fprintf(stderr, "%s:%d: fuzz invariant violated: %s\n", file, line, what.c_str());
  std::fflush(stderr);
  std::abort();
}
#define FUZZ_CHECK(cond, ...)                                                         \
  do {                                                                                \
    if (!(cond)) ::meshseq::fuzz::fail(__FILE__, __LINE__, fmt::format(__VA_ARGS__)); \
  } while (0)

// What every failure the library reports must look like: a documented code
// that is not kInternal (a bug) and one non-empty line of text.
inline void check_failure(const Status& s) {
  FUZZ_CHECK(!s.ok(), "expected a failure");
  FUZZ_CHECK(s.code() != StatusCode::kInternal, "internal error: {}", s.message());
  FUZZ_CHECK(!s.message().empty(), "failure without a message ({})", status_code_name(s.code()));
  FUZZ_CHECK(s.message().find('\n') == std::string::npos, "message of several lines: {}", s.message());
}

// Consumes the fuzzer's bytes front to back; past the end every value is 0.
class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  size_t remaining() const { return size_ - pos_; }
  uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  uint16_t u16() { return static_cast<uint16_t>(u8() | u8() << 8); }
  uint32_t u32() { return u16() | static_cast<uint32_t>(u16()) << 16; }
  bool flag() { return u8() & 1; }
  // A value in [lo, hi] (inclusive), from one or two bytes.
  uint32_t range(uint32_t lo, uint32_t hi) {
    const uint32_t span = hi - lo + 1;
    const uint32_t v = span <= 256 ? u8() : u16();
    return lo + v % span;
  }
  float f32() {
    const uint32_t u = u32();
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }
  std::span<const uint8_t> take(size_t n) {
    n = n < remaining() ? n : remaining();
    std::span<const uint8_t> s(data_ + pos_, n);
    pos_ += n;
    return s;
  }
  std::span<const uint8_t> rest() { return take(remaining()); }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

// Writes `bytes` to <per-process temporary folder>/<name> and returns its
// path (the folder is removed at exit).
std::string write_temp_file(const std::string& name, std::span<const uint8_t> bytes);

}  // namespace meshseq::fuzz
