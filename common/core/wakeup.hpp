#pragma once
// A process loop's doorbell: DDS callbacks (and other threads) ring it after handing data over, the loop
// sleeps on it. Counting rings rather than a flag means no ring between two waits is lost.
//
// Rings come on channels (one per kind of input, e.g. the clock, the own ground truth, the peers' samples), each
// ring saying how many samples it handed over. A loop that knows what it lacks sleeps until that channel has
// brought enough samples: an agent of a 16-vehicle swarm waiting for the clock is not woken by fifteen poses
// first. Each wake-up is a context switch, and in lockstep they were most of an agent's kernel time.

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <type_traits>

namespace swarm {

class Wakeup {
 public:
  static constexpr int kChannels = 8;
  static constexpr int kAnyChannel = -1;

  // `samples` handed over on `channel` (in [0, kChannels)).
  void notify(int channel = 0, std::uint64_t samples = 1) {
    bool wake = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++total_;
      counts_[static_cast<std::size_t>(channel)] += samples;
      wake = want_channel_ == kAnyChannel ||
             (want_channel_ == channel && counts_[static_cast<std::size_t>(channel)] >= want_count_);
    }
    if (wake) cv_.notify_all();
  }

  // How many rings so far: a loop that remembers it before taking its inputs knows after some other work
  // whether anything came meanwhile (rings() != remembered) without sleeping on a ring it already missed.
  std::uint64_t rings() {
    std::lock_guard<std::mutex> lock(mutex_);
    return total_;
  }

  // Waits until `ready` is true or `timeout` passes; returns ready(). `ready` is checked after every ring, or,
  // when it takes (int& channel, std::uint64_t& samples) and sets them on returning false, only once that many
  // more samples came on that channel (a lower bound of what it still lacks: each missing input needs at
  // least one sample of its own; kAnyChannel, the default, is any ring).
  template <class Pred, class Rep, class Period>
  bool waitFor(Pred ready, std::chrono::duration<Rep, Period> timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      const std::uint64_t seen_total = total_;
      const std::array<std::uint64_t, kChannels> seen = counts_;
      lock.unlock();
      int channel = kAnyChannel;
      std::uint64_t samples = 1;
      if (check(ready, channel, samples)) return true;
      lock.lock();
      if (channel < 0 || channel >= kChannels) channel = kAnyChannel;
      want_channel_ = channel;
      want_count_ =
          channel == kAnyChannel ? 0 : seen[static_cast<std::size_t>(channel)] + std::max<std::uint64_t>(samples, 1);
      const bool rung = cv_.wait_until(lock, deadline, [&] {
        return channel == kAnyChannel ? total_ != seen_total
                                      : counts_[static_cast<std::size_t>(channel)] >= want_count_;
      });
      want_channel_ = kAnyChannel;
      if (!rung) {
        lock.unlock();
        return check(ready, channel, samples);
      }
    }
  }

 private:
  template <class Pred>
  static bool check(Pred& ready, int& channel, std::uint64_t& samples) {
    if constexpr (std::is_invocable_v<Pred&, int&, std::uint64_t&>) {
      return ready(channel, samples);
    } else {
      return ready();
    }
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t total_ = 0;
  std::array<std::uint64_t, kChannels> counts_{};
  int want_channel_ = kAnyChannel;  // what the waiting loop waits for (kAnyChannel: any ring, or nobody waits)
  std::uint64_t want_count_ = 0;
};

}  // namespace swarm
