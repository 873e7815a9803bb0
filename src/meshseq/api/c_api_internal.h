// What the C API's units share (c_api.cpp in the decoder library,
// c_api_encode.cpp in the full one): the per-thread message, the mapping of
// Status to msq_status, and the guard that keeps exceptions inside. Built on
// the public headers alone, like any user of the library.
#pragma once

#include <new>
#include <stdexcept>
#include <string>

#include "meshseq/meshseq.h"
#include "meshseq/meshseq_c.h"

namespace meshseq::c_api {

// Sets msq_last_error() and returns `code` (MSQ_OK clears the message).
msq_status set_error(msq_status code, const std::string& message) noexcept;
// The same with the message "function: what", built without throwing (for
// the guard's handlers, where memory may be short).
msq_status set_error(msq_status code, const char* function, const char* what) noexcept;
// The Status as msq_status, its message in msq_last_error().
msq_status report(const Status& status) noexcept;
inline msq_status ok() noexcept { return set_error(MSQ_OK, std::string()); }
inline msq_status invalid(const char* function, const std::string& what) {
  return set_error(MSQ_INVALID_ARGUMENT, std::string(function) + ": " + what);
}

// Runs `body` (returning msq_status) so that no exception leaves it: memory
// that cannot be had is MSQ_OUT_OF_MEMORY, anything else MSQ_INTERNAL.
template <typename F>
msq_status guarded(const char* function, F&& body) noexcept {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return set_error(MSQ_OUT_OF_MEMORY, function, "out of memory");
  } catch (const std::exception& e) {
    return set_error(MSQ_INTERNAL, function, e.what());
  } catch (...) {
    return set_error(MSQ_INTERNAL, function, "internal error");
  }
}

}  // namespace meshseq::c_api
