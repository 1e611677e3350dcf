#pragma once
// A process loop's doorbell: DDS callbacks (and other threads) ring it after handing data over, the loop
// sleeps on it. Counting rings rather than a flag means no ring between two waits is lost.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace swarm {

class Wakeup {
 public:
  void notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++rings_;
    }
    cv_.notify_all();
  }

  // Waits until `ready()` is true (checked after every ring) or `timeout` passes; returns ready().
  template <class Pred, class Rep, class Period>
  bool waitFor(Pred ready, std::chrono::duration<Rep, Period> timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      const std::uint64_t seen = rings_;
      lock.unlock();
      if (ready()) return true;
      lock.lock();
      if (!cv_.wait_until(lock, deadline, [&] { return rings_ != seen; })) {
        lock.unlock();
        return ready();
      }
    }
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t rings_ = 0;
};

}  // namespace swarm
