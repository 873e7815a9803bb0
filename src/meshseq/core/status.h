// Status and StatusOr (defined in the public header, meshseq/meshseq.h): how
// every layer of meshseq reports failure, and the internal helpers that make
// them.
//
// No exception crosses the library API. A failing function returns a Status
// with a code (what kind of failure, so callers can branch) and one human
// message that already names the place: "chicken.pc2: frame 12: truncated
// (need 36360 bytes at offset 436352, file has 400000)". Layers that add
// context prepend it with Status::context().
#pragma once

#include <fmt/format.h>

#include <new>
#include <stdexcept>
#include <string>
#include <utility>

#include "meshseq/meshseq.h"

namespace meshseq {

// Shorthands: return Corrupt("bad magic {:08x}", m);
template <typename... Args>
Status make_status(StatusCode code, fmt::format_string<Args...> f, Args&&... args) {
  return Status(code, fmt::format(f, std::forward<Args>(args)...));
}
#define MESHSEQ_DEFINE_STATUS_MAKER(Name, Code)                                   \
  template <typename... Args>                                                     \
  Status Name(fmt::format_string<Args...> f, Args&&... args) {                    \
    return Status(StatusCode::Code, fmt::format(f, std::forward<Args>(args)...)); \
  }
MESHSEQ_DEFINE_STATUS_MAKER(InvalidArgument, kInvalidArgument)
MESHSEQ_DEFINE_STATUS_MAKER(IoError, kIoError)
MESHSEQ_DEFINE_STATUS_MAKER(Corrupt, kCorrupt)
MESHSEQ_DEFINE_STATUS_MAKER(Truncated, kTruncated)
MESHSEQ_DEFINE_STATUS_MAKER(Unsupported, kUnsupported)
MESHSEQ_DEFINE_STATUS_MAKER(LimitExceeded, kLimitExceeded)
MESHSEQ_DEFINE_STATUS_MAKER(Internal, kInternal)
#undef MESHSEQ_DEFINE_STATUS_MAKER

// The library's API boundary: runs `body` (returning Status or StatusOr<T>)
// and turns an allocation that failed into a kOutOfMemory Status naming
// `what` (std::bad_alloc, or std::length_error for a size no container
// holds). Every count is checked against the documented limits and the input
// size before it is allocated, but what those allow may still be more than
// the machine has; so the public functions run their work through this, and
// no exception leaves the library.
template <typename F>
auto no_throw(std::string_view what, F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kOutOfMemory, fmt::format("{}: out of memory", what));
  } catch (const std::length_error&) {
    return Status(StatusCode::kOutOfMemory, fmt::format("{}: out of memory (size beyond a container's)", what));
  }
}

#define MESHSEQ_CONCAT_INNER(a, b) a##b
#define MESHSEQ_CONCAT(a, b) MESHSEQ_CONCAT_INNER(a, b)

// Returns from the enclosing function if `expr` (a Status) is not ok.
#define MESHSEQ_RETURN_IF_ERROR(expr)                  \
  do {                                                 \
    ::meshseq::Status meshseq_status_ = (expr);        \
    if (!meshseq_status_.ok()) return meshseq_status_; \
  } while (0)

// MESHSEQ_ASSIGN_OR_RETURN(auto x, f()); declares/assigns x from a StatusOr.
#define MESHSEQ_ASSIGN_OR_RETURN(lhs, expr) \
  MESHSEQ_ASSIGN_OR_RETURN_IMPL(MESHSEQ_CONCAT(meshseq_statusor_, __LINE__), lhs, expr)
#define MESHSEQ_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                                  \
  if (!tmp.ok()) return std::move(tmp).take_status(); \
  lhs = std::move(tmp).value()

}  // namespace meshseq
