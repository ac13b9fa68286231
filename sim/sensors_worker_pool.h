// Private to sim (sensors): a small persistent pool of std::threads that runs the jobs of one call
// at a time (used by the camera to render tiles on every core without spawning threads per frame).
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace evb::sim {

/// Runs `jobs` calls of a function on `threads` threads (the caller is one of them), returning when
/// all are done. Jobs are handed out through an atomic counter, so their order is unspecified.
class WorkerPool {
 public:
  explicit WorkerPool(int threads) {
    if (threads < 1) threads = 1;
    for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { workerLoop(); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    start_.notify_all();
    for (std::thread& worker : workers_) worker.join();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threadCount() const { return static_cast<int>(workers_.size()) + 1; }

  void run(int jobs, const std::function<void(int)>& fn) {
    if (workers_.empty() || jobs <= 1) {
      for (int j = 0; j < jobs; ++j) fn(j);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = &fn;
      jobs_ = jobs;
      next_.store(0, std::memory_order_relaxed);
      busy_ = static_cast<int>(workers_.size());
      ++generation_;
    }
    start_.notify_all();
    drain(fn, jobs);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return busy_ == 0; });
    fn_ = nullptr;
  }

 private:
  void drain(const std::function<void(int)>& fn, int jobs) {
    for (int j = next_.fetch_add(1, std::memory_order_relaxed); j < jobs;
         j = next_.fetch_add(1, std::memory_order_relaxed)) {
      fn(j);
    }
  }

  void workerLoop() {
    std::uint64_t seen = 0;
    for (;;) {
      const std::function<void(int)>* fn;
      int jobs;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        start_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        fn = fn_;
        jobs = jobs_;
      }
      drain(*fn, jobs);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        --busy_;
      }
      done_.notify_one();
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  const std::function<void(int)>* fn_ = nullptr;
  int jobs_ = 0;
  int busy_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  std::atomic<int> next_{0};
};

}  // namespace evb::sim
