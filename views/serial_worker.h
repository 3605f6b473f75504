// One thread that runs submitted tasks in order, for occ video's two pipelines (the next frame's
// panel preparation; composing and encoding). A std::async thread per task and frame also began
// on a fresh jemalloc arena each time (they are handed out round-robin) and page-faulted its
// buffers anew: ~3,000 faults a frame, mostly read_npz's 3.8 MB of a forecast.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>

namespace occ::views {

class SerialWorker {
 public:
  SerialWorker() : thread_([this] { run(); }) {}
  // Runs what is queued, then joins: declare a worker after everything its tasks use.
  ~SerialWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }
  SerialWorker(const SerialWorker&) = delete;
  SerialWorker& operator=(const SerialWorker&) = delete;

  // The future holds the task's result or its exception.
  template <class F>
  std::future<std::invoke_result_t<F>> submit(F&& task) {
    using Result = std::invoke_result_t<F>;
    auto packaged = std::make_shared<std::packaged_task<Result()>>(std::forward<F>(task));
    std::future<Result> result = packaged->get_future();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      tasks_.emplace_back([packaged] { (*packaged)(); });
    }
    cv_.notify_one();
    return result;
  }

 private:
  void run() {
    for (;;) {
      std::function<void()> task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [this] { return stop_ || !tasks_.empty(); });
        if (tasks_.empty()) return;  // stopping, nothing left
        task = std::move(tasks_.front());
        tasks_.pop_front();
      }
      task();
    }
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> tasks_;
  bool stop_ = false;
  std::thread thread_;  // last: starts once the rest is built
};

}  // namespace occ::views
