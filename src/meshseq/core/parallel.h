// Running independent pieces of work at once (a GOF's entropy-coded streams
// decode independently). Without threads (the WASM build) they run in turn.
#pragma once

#include <functional>
#include <span>
#include <vector>

namespace meshseq {

// Runs every task and returns whether all returned true. Tasks must not
// share mutable state. With `costs` (one estimate per task), the costliest
// start first: the longest-processing-time-first rule, which keeps the
// threads' loads even when the tasks differ in size.
bool run_all(std::vector<std::function<bool()>>& tasks, std::span<const double> costs = {});

}  // namespace meshseq
