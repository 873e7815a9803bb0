#include "meshseq/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <numeric>

#if MESHSEQ_HAS_THREADS
#include <thread>
#endif
#if defined(__EMSCRIPTEN_PTHREADS__)
#include <pthread.h>
#endif

namespace meshseq {

bool run_all(std::vector<std::function<bool()>>& tasks, std::span<const double> costs,
             [[maybe_unused]] unsigned max_threads) {
  std::atomic<bool> ok{true};
  // An exception may not leave a worker thread (std::terminate): the first
  // one thrown is kept and thrown again on the calling thread, once every
  // thread is done.
  std::mutex error_mutex;
  std::exception_ptr error;
  auto run_one = [&](std::function<bool()>& task) {
    try {
      if (!task()) ok = false;
    } catch (...) {
      ok = false;
      std::lock_guard lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  std::vector<size_t> order(tasks.size());
  std::iota(order.begin(), order.end(), size_t{0});
  if (costs.size() == tasks.size()) {
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return costs[a] > costs[b]; });
  }
#if !defined(__EMSCRIPTEN__)
  const unsigned cores = max_threads ? max_threads : std::thread::hardware_concurrency();
  const size_t threads = std::min<size_t>(tasks.size(), std::max(1u, cores));
  if (threads > 1) {
    // Workers take tasks in order from a shared counter.
    std::atomic<size_t> next{0};
    auto work = [&] {
      for (size_t i = next++; i < tasks.size(); i = next++) run_one(tasks[order[i]]);
    };
    std::vector<std::thread> pool;
    try {
      for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
    } catch (...) {
      // No thread to be had: the calling thread does all the work.
    }
    work();
    for (auto& t : pool) t.join();
    if (error) std::rethrow_exception(error);
    return ok;
  }
#endif
  for (auto& task : tasks) run_one(task);
  if (error) std::rethrow_exception(error);
  return ok;
}

#if MESHSEQ_HAS_THREADS
#if defined(__EMSCRIPTEN_PTHREADS__)
// Emscripten: std::thread would abort where the workers run out (no C++
// exceptions in the WASM build); pthread_create says EAGAIN instead.
struct WorkerPool::Threads {
  std::vector<pthread_t> list;
  bool start(WorkerPool* pool) {
    auto entry = [](void* p) -> void* {
      static_cast<WorkerPool*>(p)->work();
      return nullptr;
    };
    pthread_t id;
    if (pthread_create(&id, nullptr, entry, pool) != 0) return false;
    list.push_back(id);
    return true;
  }
  void join() {
    for (pthread_t id : list) pthread_join(id, nullptr);
  }
};
#else
struct WorkerPool::Threads {
  std::vector<std::thread> list;
  bool start(WorkerPool* pool) {
    try {
      list.emplace_back([pool] { pool->work(); });
      return true;
    } catch (...) {
      return false;  // no thread to be had
    }
  }
  void join() {
    for (auto& t : list) t.join();
  }
};
#endif

std::unique_ptr<WorkerPool> WorkerPool::create(size_t threads) {
  if (threads == 0) return nullptr;
  std::unique_ptr<WorkerPool> pool(new WorkerPool());
  pool->threads_ = std::make_unique<Threads>();
  // What started is used, or none.
  for (size_t t = 0; t < threads && pool->threads_->start(pool.get()); ++t) {
  }
  pool->thread_count_ = pool->threads_->list.size();
  if (pool->thread_count_ == 0) return nullptr;
  return pool;
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    jobs_.clear();
  }
  wake_.notify_all();
  threads_->join();
}

void WorkerPool::enqueue(std::function<void()> job, bool first) {
  {
    std::lock_guard lock(mutex_);
    if (first) {
      jobs_.push_front(std::move(job));
    } else {
      jobs_.push_back(std::move(job));
    }
  }
  wake_.notify_one();
}

void WorkerPool::work() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
      if (stop_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();
  }
}
#else
struct WorkerPool::Threads {};
std::unique_ptr<WorkerPool> WorkerPool::create(size_t) { return nullptr; }
WorkerPool::~WorkerPool() = default;
void WorkerPool::enqueue(std::function<void()> job, bool) { job(); }
void WorkerPool::work() {}
#endif

void SharedJob::run() {
  for (uint32_t i = next_++; i < parts_; i = next_++) {
    std::exception_ptr thrown;
    try {
      part_(i);
    } catch (...) {
      thrown = std::current_exception();
    }
    std::lock_guard lock(mutex_);
    if (thrown && !error_) error_ = thrown;
    if (++done_ == parts_) done_changed_.notify_all();
  }
}

void SharedJob::finish() {
  run();
  std::unique_lock lock(mutex_);
  done_changed_.wait(lock, [&] { return done_ == parts_; });
  if (error_) std::rethrow_exception(error_);
}

}  // namespace meshseq
