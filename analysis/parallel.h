// A small work-sharing loop: body(index, worker) for every index in [0, count) on `threads`
// workers (each index once, in no particular order). The first exception stops the remaining
// work and is rethrown on the calling thread. Each worker owns its accumulators; callers merge.
#pragma once

#include <cstddef>
#include <functional>
#include <mutex>
#include <string>

namespace occ {

void parallel_for(size_t count, int threads,
                  const std::function<void(size_t index, int worker)>& body);

// Serialises progress callbacks from worker threads and counts what is done.
class ProgressCounter {
 public:
  using Fn = std::function<void(size_t done, size_t total, const std::string& label)>;
  ProgressCounter(Fn fn, size_t total) : fn_(std::move(fn)), total_(total) {}
  void tick(const std::string& label) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    if (fn_) fn_(done_, total_, label);
  }

 private:
  Fn fn_;
  size_t total_, done_ = 0;
  std::mutex mutex_;
};

}  // namespace occ
