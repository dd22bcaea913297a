#include "parallel_for.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace deformd::planner::library_detail {

void ParallelFor(std::size_t count, int jobs,
                 const std::function<void(std::size_t index, int worker)>& body,
                 const std::function<void(std::size_t done)>& progress) {
  if (count == 0) {
    if (progress) progress(0);
    return;
  }
  jobs = static_cast<int>(std::min<std::size_t>(std::max(jobs, 1), count));
  if (jobs == 1) {
    for (std::size_t i = 0; i < count; ++i) {
      body(i, 0);
      if (progress) progress(i + 1);
    }
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::condition_variable wake;
  std::exception_ptr error;
  auto work = [&](int worker) {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= count || stop.load()) break;
      try {
        body(i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        stop = true;
      }
      done.fetch_add(1);
      wake.notify_one();
    }
    wake.notify_one();
  };
  std::vector<std::thread> threads;
  threads.reserve(jobs);
  for (int w = 0; w < jobs; ++w) threads.emplace_back(work, w);
  std::size_t reported = 0;
  {
    std::unique_lock<std::mutex> lock(mutex);
    while (!stop.load() && done.load() < count) {
      wake.wait_for(lock, std::chrono::milliseconds(200));
      const std::size_t now = done.load();
      if (progress && now != reported && !stop.load()) {
        reported = now;
        lock.unlock();
        progress(now);
        lock.lock();
      }
    }
  }
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  if (progress && reported != count) progress(count);
}

}  // namespace deformd::planner::library_detail
