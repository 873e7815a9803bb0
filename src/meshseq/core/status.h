// Status and StatusOr: how every layer of meshseq reports failure.
//
// No exception crosses the library API. A failing function returns a Status
// with a code (what kind of failure, so callers can branch) and one human
// message that already names the place: "chicken.pc2: frame 12: truncated
// (need 36360 bytes at offset 436352, file has 400000)". Layers that add
// context prepend it with Status::context().
#pragma once

#include <fmt/format.h>

#include <cassert>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace meshseq {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // the caller asked for something impossible (usage)
  kIoError,          // open/read/write/rename failed
  kCorrupt,          // the input's bytes are not a valid file of the format
  kTruncated,        // the input ends early
  kUnsupported,      // valid but not handled (version, feature)
  kLimitExceeded,    // valid but beyond a documented decoder limit
  kOutOfMemory,      // within the limits, but memory could not be had
  kInternal,         // a bug in meshseq
};

const char* status_code_name(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {
    assert(code != StatusCode::kOk);
  }

  static Status ok_status() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Prepends "prefix: " to the message (no-op on success).
  Status context(std::string_view prefix) && {
    if (!ok()) message_ = fmt::format("{}: {}", prefix, message_);
    return std::move(*this);
  }
  Status context(std::string_view prefix) const& {
    Status copy = *this;
    return std::move(copy).context(prefix);
  }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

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

template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT
    assert(!status_.ok());
    if (status_.ok()) status_ = Status(StatusCode::kInternal, "StatusOr built from an ok Status");
  }

  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  Status take_status() && { return std::move(status_); }

  T& value() & {
    assert(ok());
    return *value_;
  }
  const T& value() const& {
    assert(ok());
    return *value_;
  }
  T&& value() && {
    assert(ok());
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }

 private:
  Status status_;
  std::optional<T> value_;
};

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
