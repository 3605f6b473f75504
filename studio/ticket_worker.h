// One background thread that handles tickets in the order they were submitted: the studio's
// exports and its world-model questions. Unlike views::SerialWorker (which finishes what is
// queued), closing the studio must not wait for work nobody will see: the destructor drops the
// queued tickets, raises `cancel` for the running one and joins.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

namespace occ::studio {

template <class Ticket>
class TicketWorker {
 public:
  // handle(ticket, cancel) runs on the worker thread, one ticket at a time; it should give up
  // soon after `cancel` becomes true. at_exit() runs on the worker thread before it ends (what
  // the handler made there, e.g. a GL context, is released on the thread that made it).
  using Handler = std::function<void(Ticket&, const std::atomic<bool>& cancel)>;
  explicit TicketWorker(Handler handle, std::function<void()> at_exit = {})
      : handle_(std::move(handle)), at_exit_(std::move(at_exit)), thread_([this] { run(); }) {}
  ~TicketWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
      queue_.clear();
    }
    cancel_.store(true);
    cv_.notify_one();
    thread_.join();
  }
  TicketWorker(const TicketWorker&) = delete;
  TicketWorker& operator=(const TicketWorker&) = delete;

  void submit(std::shared_ptr<Ticket> ticket) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(ticket));
    }
    cv_.notify_one();
  }

 private:
  void run() {
    for (;;) {
      std::shared_ptr<Ticket> t;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
        if (stopping_) break;
        t = std::move(queue_.front());
        queue_.pop_front();
      }
      handle_(*t, cancel_);
    }
    if (at_exit_) at_exit_();
  }

  Handler handle_;
  std::function<void()> at_exit_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Ticket>> queue_;
  bool stopping_ = false;
  std::atomic<bool> cancel_{false};
  std::thread thread_;  // last: starts once the rest is built
};

}  // namespace occ::studio
