// views/serial_worker.h: tasks run in order on one thread, results and exceptions come back
// through the futures, and the destructor runs what is still queued before it joins.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "views/serial_worker.h"

namespace occ::views {
namespace {

TEST(SerialWorker, RunsTasksInOrderOnOneOtherThread) {
  std::vector<int> order;
  std::vector<std::thread::id> threads;
  std::vector<std::future<int>> results;
  {
    SerialWorker worker;
    for (int i = 0; i < 20; ++i)
      results.push_back(worker.submit([&, i] {
        if (i == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
        order.push_back(i);  // no lock: one thread runs them all, one after another
        threads.push_back(std::this_thread::get_id());
        return i * i;
      }));
    for (int i = 0; i < 20; ++i) EXPECT_EQ(results[size_t(i)].get(), i * i);
  }
  ASSERT_EQ(order.size(), 20u);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(order[size_t(i)], i);
  for (const std::thread::id& id : threads) {
    EXPECT_EQ(id, threads.front());
    EXPECT_NE(id, std::this_thread::get_id());
  }
}

TEST(SerialWorker, AnExceptionReachesItsFutureAndTheWorkerGoesOn) {
  SerialWorker worker;
  std::future<int> bad = worker.submit([]() -> int { throw std::runtime_error("frame 7"); });
  std::future<int> good = worker.submit([] { return 3; });
  try {
    bad.get();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "frame 7");
  }
  EXPECT_EQ(good.get(), 3);
}

TEST(SerialWorker, DestructorRunsWhatIsQueued) {
  std::atomic<int> done{0};
  {
    SerialWorker worker;
    for (int i = 0; i < 5; ++i)
      worker.submit([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        ++done;
      });
  }  // futures dropped: nothing waited for them
  EXPECT_EQ(done.load(), 5);
}

}  // namespace
}  // namespace occ::views
