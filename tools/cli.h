// The meshseq command-line tool: a thin layer over the library. Each
// subcommand lives in cmd_<name>.cpp and registers itself with add_<name>();
// its run function returns the process exit status (0 ok, 1 failure with one
// line on stderr, 2 usage error).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "meshseq/core/status.h"

namespace meshseq::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// Where a subcommand's action goes once CLI11 has parsed its options.
using Action = std::function<int()>;

// Prints "meshseq: <message>" on stderr and returns 1 (0 for ok). Usage
// errors (exit 2) are CLI11 parse errors and the commands' own argument
// checks, reported with usage_error().
int report(const Status& status);
int usage_error(const std::string& message);

// For the encoder's process: memory freed stays with the allocator for the
// next allocation of its size instead of going back to the system (glibc:
// fixed mmap and trim thresholds). The encoder's dense products allocate and
// free packing buffers of a few hundred KB many times per window, on threads
// started per product; given back each time, each one's pages were faulted in
// again. Costs peak memory (docs/DECISIONS.md "Page faults of the encoder's
// products"). Elsewhere a no-op.
void keep_freed_memory();

void add_convert(CLI::App& app, Action& action);
void add_info(CLI::App& app, Action& action);
void add_eval(CLI::App& app, Action& action);
void add_encode(CLI::App& app, Action& action);
void add_decode(CLI::App& app, Action& action);
void add_demo(CLI::App& app, Action& action);
void add_view(CLI::App& app, Action& action);

}  // namespace meshseq::cli
