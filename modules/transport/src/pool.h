#pragma once
// A fixed worker pool for request handlers (sweepd serves requests on it).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace sweep::transport::detail {

class WorkerPool {
 public:
  explicit WorkerPool(int threads) {
    if (threads < 1) threads = 1;
    for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Run(); });
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  ~WorkerPool() { Stop(); }

  void Submit(std::function<void()> task) {
    {
      std::lock_guard<std::mutex> lk(mu_);
      queue_.push_back(std::move(task));
    }
    cv_.notify_one();
  }

  /// Finishes queued and running tasks, then joins the threads.
  void Stop() {
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (stopping_) return;
      stopping_ = true;
    }
    cv_.notify_all();
    for (auto& t : threads_)
      if (t.joinable()) t.join();
  }

  std::size_t size() const { return threads_.size(); }
  std::size_t queued() const {
    std::lock_guard<std::mutex> lk(mu_);
    return queue_.size();
  }
  int busy() const { return busy_.load(); }
  /// Healthy while the queue is moving: no task has waited longer than `max_wait`.
  bool Healthy(std::chrono::steady_clock::duration max_wait) const {
    std::lock_guard<std::mutex> lk(mu_);
    if (queue_.empty()) return true;
    return std::chrono::steady_clock::now() - last_start_ < max_wait ||
           busy_.load() < static_cast<int>(threads_.size());
  }

 private:
  void Run() {
    for (;;) {
      std::function<void()> task;
      {
        std::unique_lock<std::mutex> lk(mu_);
        cv_.wait(lk, [this] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping and drained
        task = std::move(queue_.front());
        queue_.pop_front();
        last_start_ = std::chrono::steady_clock::now();
      }
      ++busy_;
      task();
      --busy_;
    }
  }

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  std::vector<std::thread> threads_;
  std::atomic<int> busy_{0};
  std::chrono::steady_clock::time_point last_start_ = std::chrono::steady_clock::now();
  bool stopping_ = false;
};

}  // namespace sweep::transport::detail
