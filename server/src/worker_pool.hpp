#pragma once
// A fixed pool of std::jthread workers for the cycle's independent per-robot solves: Run(n, f)
// calls f(k) for every k in [0, n) across the workers and the calling thread, and returns when
// all are done. Internal to server/.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <stop_token>
#include <thread>
#include <vector>

namespace wardfleet::server {

class WorkerPool {
 public:
  /// `threads` >= 1 in all, the calling thread included (threads - 1 workers are started).
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Calls f(k) once for each k in [0, n); f must not throw (an exception is swallowed and
  /// counted in failures()).
  void Run(std::size_t n, const std::function<void(std::size_t)>& f);
  long failures() const { return failures_.load(); }
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

 private:
  void Work(std::stop_token stop);
  void Drain();

  std::mutex mu_;
  std::condition_variable_any wake_;
  std::condition_variable done_;
  const std::function<void(std::size_t)>* job_ = nullptr;
  std::size_t n_ = 0;
  std::atomic<std::size_t> next_{0};
  std::size_t remaining_ = 0;
  std::size_t active_ = 0;  // workers not yet done with this generation
  unsigned long generation_ = 0;
  std::atomic<long> failures_{0};
  std::vector<std::jthread> workers_;
};

}  // namespace wardfleet::server
