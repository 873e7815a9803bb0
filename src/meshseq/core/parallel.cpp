#include "meshseq/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <numeric>

#if !defined(__EMSCRIPTEN__)
#include <thread>
#endif

namespace meshseq {

bool run_all(std::vector<std::function<bool()>>& tasks, std::span<const double> costs) {
  std::atomic<bool> ok{true};
  std::vector<size_t> order(tasks.size());
  std::iota(order.begin(), order.end(), size_t{0});
  if (costs.size() == tasks.size()) {
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return costs[a] > costs[b]; });
  }
#if !defined(__EMSCRIPTEN__)
  const size_t threads = std::min<size_t>(tasks.size(), std::max(1u, std::thread::hardware_concurrency()));
  if (threads > 1) {
    // Workers take tasks in order from a shared counter.
    std::atomic<size_t> next{0};
    auto work = [&] {
      for (size_t i = next++; i < tasks.size(); i = next++) {
        if (!tasks[order[i]]()) ok = false;
      }
    };
    std::vector<std::thread> pool;
    try {
      for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
    } catch (...) {
      // No thread to be had: the calling thread does all the work.
    }
    work();
    for (auto& t : pool) t.join();
    return ok;
  }
#endif
  for (auto& task : tasks) {
    if (!task()) ok = false;
  }
  return ok;
}

}  // namespace meshseq
