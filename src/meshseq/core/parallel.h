// Running independent pieces of work at once (a GOF's entropy-coded streams
// decode independently). Without threads (the WASM build) they run in turn.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

// Whether this build has threads: every native build, and a WASM build
// compiled with -pthread (scripts/build_wasm.sh's threaded variant). There
// threads come from the pool of workers the module starts with and must be
// started from the module's main thread: only WorkerPool::create() starts
// any (run_all() runs its tasks in turn), and a pool exhausted gives fewer
// threads, not an error.
#if !defined(__EMSCRIPTEN__) || defined(__EMSCRIPTEN_PTHREADS__)
#define MESHSEQ_HAS_THREADS 1
#else
#define MESHSEQ_HAS_THREADS 0
#endif

namespace meshseq {

// Runs every task and returns whether all returned true. Tasks must not
// share mutable state. With `costs` (one estimate per task), the costliest
// start first: the longest-processing-time-first rule, which keeps the
// threads' loads even when the tasks differ in size. `threads`: at most that
// many threads, the caller's included (0: one per core; 1: the caller alone).
// A task that throws counts as failed; once all are done, the first
// exception thrown is thrown again on the calling thread.
bool run_all(std::vector<std::function<bool()>>& tasks, std::span<const double> costs = {}, unsigned threads = 0);

// Long-lived worker threads that run submitted jobs in submission order (the
// decoder's pipeline across GOFs). Jobs must not throw. The destructor drops
// the jobs not started and waits for the running ones. Without threads (the
// one-thread WASM build, or none to be had) create() returns null: run the
// work inline.
class WorkerPool {
 public:
  static std::unique_ptr<WorkerPool> create(size_t threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  void submit(std::function<void()> job) { enqueue(std::move(job), false); }
  // Ahead of every job not started (work that something already waits for).
  void submit_first(std::function<void()> job) { enqueue(std::move(job), true); }
  size_t threads() const { return thread_count_; }

 private:
  WorkerPool() = default;
  // At the back of the queue, or with `first` at its front.
  void enqueue(std::function<void()> job, bool first);
  void work();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  [[maybe_unused]] bool stop_ = false;
  size_t thread_count_ = 0;
  struct Threads;
  std::unique_ptr<Threads> threads_;
};

// Work in independent parts that a worker thread (run(), submitted to a
// WorkerPool) and the thread that needs the result (finish()) take between
// them: each takes the parts not yet taken, so the result comes as soon as
// both can make it, and finish() never waits for a worker that has not
// started. An exception thrown by a part is kept, and finish() throws it
// once every part is done (the worker's run() never throws).
class SharedJob {
 public:
  SharedJob(uint32_t parts, std::function<void(uint32_t)> part) : parts_(parts), part_(std::move(part)) {}
  SharedJob(const SharedJob&) = delete;
  SharedJob& operator=(const SharedJob&) = delete;

  // Takes parts until none is left.
  void run();
  // run(), then waits for the parts that others took.
  void finish();

 private:
  const uint32_t parts_;
  const std::function<void(uint32_t)> part_;
  std::atomic<uint32_t> next_{0};
  std::mutex mutex_;
  std::condition_variable done_changed_;
  uint32_t done_ = 0;
  std::exception_ptr error_;
};

}  // namespace meshseq
