#include "worker_pool.hpp"

#include <algorithm>

namespace wardfleet::server {

WorkerPool::WorkerPool(int threads) {
  for (int i = 1; i < std::max(1, threads); ++i) {
    workers_.emplace_back([this](std::stop_token st) { Work(st); });
  }
}

WorkerPool::~WorkerPool() {
  for (auto& w : workers_) w.request_stop();
  wake_.notify_all();
  workers_.clear();  // joins
}

void WorkerPool::Drain() {
  for (;;) {
    const std::size_t k = next_.fetch_add(1);
    if (k >= n_) return;
    try {
      (*job_)(k);
    } catch (...) {
      ++failures_;
    }
    std::lock_guard lk(mu_);
    --remaining_;
  }
}

void WorkerPool::Work(std::stop_token stop) {
  unsigned long seen = 0;
  for (;;) {
    {
      std::unique_lock lk(mu_);
      if (!wake_.wait(lk, stop, [&] { return generation_ != seen; })) return;
      seen = generation_;
    }
    Drain();
    std::lock_guard lk(mu_);
    if (--active_ == 0) done_.notify_all();
  }
}

void WorkerPool::Run(std::size_t n, const std::function<void(std::size_t)>& f) {
  if (n == 0) return;
  {
    std::lock_guard lk(mu_);
    job_ = &f;
    n_ = n;
    next_.store(0);
    remaining_ = n;
    active_ = workers_.size();
    ++generation_;
  }
  wake_.notify_all();
  Drain();
  std::unique_lock lk(mu_);
  // Every worker has left Drain too, so none can take an index of the next Run's counter.
  done_.wait(lk, [&] { return remaining_ == 0 && active_ == 0; });
  job_ = nullptr;
}

}  // namespace wardfleet::server
