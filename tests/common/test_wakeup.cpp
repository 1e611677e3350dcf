// The process loop's doorbell: a loop that says what it lacks sleeps through rings of other channels and
// through fewer samples than it needs, and no ring is lost.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "common/core/wakeup.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;

TEST(Wakeup, ALoopWaitingForOneChannelSleepsThroughTheOthers) {
  Wakeup w;
  int checks = 0;
  std::atomic<bool> clock{false};
  std::thread rings([&] {
    for (int i = 0; i < 10; ++i) {
      w.notify(2);  // e.g. peers' poses
      std::this_thread::sleep_for(1ms);
    }
    clock = true;
    w.notify(1);
  });
  const bool ok = w.waitFor(
      [&](int& channel, std::uint64_t& samples) {
        ++checks;
        channel = 1;
        samples = 1;
        return clock.load();
      },
      30s);
  rings.join();
  EXPECT_TRUE(ok);
  EXPECT_EQ(checks, 2) << "checked once at first and once when the awaited channel rang, never for the others";
}

TEST(Wakeup, ALoopSleepsUntilAsManySamplesCameAsItLacks) {
  Wakeup w;
  int checks = 0;
  std::atomic<int> arrived{0};
  std::thread rings([&] {
    for (int i = 0; i < 10; ++i) {
      std::this_thread::sleep_for(1ms);
      ++arrived;
      w.notify(1, 1);
    }
  });
  const bool ok = w.waitFor(
      [&](int& channel, std::uint64_t& samples) {
        ++checks;
        channel = 1;
        samples = static_cast<std::uint64_t>(10 - arrived);
        return arrived == 10;
      },
      30s);
  rings.join();
  EXPECT_TRUE(ok);
  // Once at first, once when ten had come; a sample counted in `arrived` before its ring can make one early.
  EXPECT_LE(checks, 3) << "not one check per sample";
}

TEST(Wakeup, ARingBeforeTheWaitIsNotLostAndAPlainPredicateWakesOnAny) {
  Wakeup w;
  std::atomic<bool> done{false};
  int checks = 0;
  EXPECT_TRUE(w.waitFor(
      [&](int& channel, std::uint64_t& samples) {
        channel = 3;
        samples = 1;
        if (checks++ == 0) w.notify(3);  // arrives between the check and the sleep
        return checks > 1;
      },
      30s));
  std::thread ring([&] {
    std::this_thread::sleep_for(1ms);
    done = true;
    w.notify(5);
  });
  EXPECT_TRUE(w.waitFor([&] { return done.load(); }, 30s));
  ring.join();
  EXPECT_FALSE(w.waitFor([] { return false; }, 10ms)) << "a wait with nothing coming ends at its timeout";
}

}  // namespace
}  // namespace swarm
