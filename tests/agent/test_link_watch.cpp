// The rule that makes an agent's DDS participant anew (agent/node/link_watch.hpp), on a fake clock with fake
// discovery events: a link that is really dead is made anew once and then works; one that is only slow, or a
// peer that is only slow or is the one that went dead, never is; a new participant that is slow to be matched
// has the doubled window before the rule can fire again.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "agent/node/link_watch.hpp"

namespace swarm::agent {
namespace {

using namespace std::chrono_literals;
using Time = LinkWatch::Time;

// A link on a fake clock: what discovery and the readers saw so far, and the rule asked every 250 ms, as
// AgentLink asks it. A reconnect makes a new participant: the world and the clock reader's match are then
// unknown to it until the script says they are discovered again (or on_reconnect does, at once).
class FakeLink {
 public:
  FakeLink() { watch_.connected(now_); }

  Time now() const { return now_; }
  std::chrono::duration<double> elapsed() const { return now_ - Time{}; }
  void worldDiscovered() { world_.discovered = now_; }
  // The world discovered and the clock reader matched, now.
  void matched() {
    worldDiscovered();
    clockMatched();
  }
  void worldGone() { world_ = {}; }
  void clockMatched() { world_.clock_matched = now_; }
  void clock() { watch_.clockArrived(now_); }
  void peer(std::uint32_t id, bool behind, std::uint64_t received, std::optional<Time> discovered) {
    for (LinkWatch::PeerView& p : peers_) {
      if (p.id == id) {
        p = {id, behind, received, discovered};
        return;
      }
    }
    peers_.push_back({id, behind, received, discovered});
  }

  // Runs the clock for `d`, calling `each` every 50 ms (before the rule is asked); counts reconnects.
  template <class Each>
  void run(std::chrono::milliseconds d, Each each) {
    for (auto t = 0ms; t < d; t += 50ms) {
      now_ += 50ms;
      each();
      if ((now_ - Time{}) % 250ms != 0ms) continue;
      if (watch_.check(now_, world_, peers_).reconnect) {
        reconnect_times.push_back(elapsed().count());
        world_ = {};  // the new participant has discovered nothing yet
        watch_.connected(now_);
        if (on_reconnect) on_reconnect();
      }
    }
  }
  void run(std::chrono::milliseconds d) {
    run(d, [] {});
  }

  std::vector<double> reconnect_times;  // seconds since the start
  std::function<void()> on_reconnect;

 private:
  LinkWatch watch_;
  Time now_{};
  LinkWatch::WorldView world_;
  std::vector<LinkWatch::PeerView> peers_;
};

// The world waits for agents: a clock every 200 ms.
auto clocksEvery200ms(FakeLink& link) {
  return [&link, n = 0]() mutable {
    if (++n % 4 == 0) link.clock();
  };
}

TEST(LinkWatch, TheWindowIsTenSecondsOrTwiceTheWorldsWaitForASilentAgent) {
  EXPECT_EQ(LinkWatch::windowFor(5.0), 10s);
  EXPECT_EQ(LinkWatch::windowFor(0.1), 10s);
  EXPECT_EQ(LinkWatch::windowFor(30.0), 60s);
}

// The world dropped this participant (it was frozen past its lease) and never hears it again: the clock
// reader keeps its match, and no clock comes. One new participant, after the window; it is matched and hears
// clocks, and no second one follows.
TEST(LinkWatch, AReallyDeadWorldLinkIsMadeAnewOnceAndThenWorks) {
  FakeLink link;
  link.run(500ms);
  link.worldDiscovered();
  link.run(300ms);
  link.clockMatched();
  link.clock();
  link.run(2000ms, clocksEvery200ms(link));  // flying (waiting), then the link dies at 2.8 s
  link.run(15000ms);
  ASSERT_EQ(link.reconnect_times.size(), 1u);
  EXPECT_NEAR(link.reconnect_times[0], 2.8 + 10.0, 0.3) << "10 s after the last clock";
  // The new participant: the world is discovered and matched within a second, clocks come.
  link.worldDiscovered();
  link.run(700ms);
  link.clockMatched();
  link.run(120000ms, clocksEvery200ms(link));
  EXPECT_EQ(link.reconnect_times.size(), 1u);
}

// After the reconnect the new participant is slow to be matched (a busy host authenticates slowly): matched
// 4 s after it was made, its first clock 15 s after that. The window has doubled (20 s), so the rule waits for
// it; with the first window it would have fired again at 10 s.
TEST(LinkWatch, ASlowMatchAfterAReconnectIsGivenTheDoubledWindow) {
  FakeLink link;
  link.matched();
  link.clock();
  link.run(12000ms);
  ASSERT_EQ(link.reconnect_times.size(), 1u);
  link.run(2000ms);
  link.worldDiscovered();
  link.run(2000ms);
  link.clockMatched();
  link.run(15000ms);  // 15 s matched without a clock: more than the first window, less than the doubled one
  EXPECT_EQ(link.reconnect_times.size(), 1u) << "a second reconnect before the back-off";
  link.clock();
  link.run(60000ms, clocksEvery200ms(link));
  EXPECT_EQ(link.reconnect_times.size(), 1u);
}

// A participant that discovers the world but is never matched with its clock writer is being discovered
// slowly, or (the mirror case) it dropped the world and the world did not drop it: made anew only after three
// windows of that, then backed off.
TEST(LinkWatch, AWorldWhoseClockWriterNeverMatchesIsMadeAnewOnlyAfterThreeWindows) {
  FakeLink link;
  link.worldDiscovered();
  link.on_reconnect = [&] { link.worldDiscovered(); };
  link.run(100000ms);
  ASSERT_EQ(link.reconnect_times.size(), 2u);
  EXPECT_NEAR(link.reconnect_times[0], 30.0, 0.3);
  EXPECT_NEAR(link.reconnect_times[1] - link.reconnect_times[0], 60.0, 0.3);
}

// Before the process has ever had a clock (the whole swarm may be authenticating), a matched clock reader
// that hears nothing is given twice the window.
TEST(LinkWatch, BeforeTheFirstClockEverTheWindowIsDoubled) {
  FakeLink link;
  link.matched();
  link.run(19500ms);
  EXPECT_TRUE(link.reconnect_times.empty());
  link.run(1000ms);
  EXPECT_EQ(link.reconnect_times.size(), 1u);
}

// A world link that stays dead: the window doubles after each reconnect that brought no clock, up to 80 s.
TEST(LinkWatch, AWorldLinkThatStaysDeadBacksOff10_20_40_80_80) {
  FakeLink link;
  link.matched();
  link.clock();
  link.on_reconnect = [&] {  // each new participant discovers the world and is matched at once, and hears nothing
    link.matched();
  };
  link.run(300000ms);
  ASSERT_GE(link.reconnect_times.size(), 5u);
  std::vector<double> gaps{link.reconnect_times[0]};
  for (std::size_t i = 1; i < 5; ++i) gaps.push_back(link.reconnect_times[i] - link.reconnect_times[i - 1]);
  const std::vector<double> expected{10, 20, 40, 80, 80};
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(gaps[i], expected[i], 0.3) << "gap " << i;
}

// Slow is not dead: a world whose lockstep ticks stall up to 5 s (it waits for a silent agent) and a peer whose
// poses come late, 8 s apart, while the world lists newer ones all the time.
TEST(LinkWatch, SlowWorldAndSlowPeersNeverMakeItAnew) {
  FakeLink link;
  link.matched();
  const Time peer_seen = link.now();
  std::uint64_t pose = 0;
  int n = 0;
  link.run(600000ms, [&] {
    ++n;
    if (n % 100 == 0) link.clock();       // a clock every 5 s
    if (n % 160 == 0) ++pose;             // a new pose of the peer every 8 s
    link.peer(2, true, pose, peer_seen);  // always behind what the world lists
  });
  EXPECT_TRUE(link.reconnect_times.empty());
}

// A world that is gone (not discovered) is not waited for this way, and a new one gets its window from its
// discovery on.
TEST(LinkWatch, AWorldThatIsGoneIsNotWaitedForAndANewOneHasItsWindow) {
  FakeLink link;
  link.matched();
  link.clock();
  link.run(3000ms);
  link.worldGone();
  link.run(60000ms);
  EXPECT_TRUE(link.reconnect_times.empty());
  link.matched();  // a resumed world: matched, and it says nothing (it dropped this participant)
  link.run(9500ms);
  EXPECT_TRUE(link.reconnect_times.empty());
  link.run(1000ms);
  EXPECT_EQ(link.reconnect_times.size(), 1u);
}

// The frozen test's never-frozen agent: the world's clocks keep coming, and peer 3, which it waits for, was
// frozen at 2 s, dropped at 7 s (its lease) and is back at 16 s (discovered again). It makes its own participant
// anew at 18 s (its world link is dead), whose pose arrives. This agent never makes its participant anew.
TEST(LinkWatch, AnAgentWhosePeerWentDeadDoesNotReconnectWhenThePeerDoes) {
  FakeLink link;
  link.matched();
  const Time peer_seen = link.now();
  link.peer(3, false, 1, peer_seen);
  link.run(2000ms, clocksEvery200ms(link));
  link.peer(3, true, 1, peer_seen);  // the world lists a pose that never came
  link.run(5000ms, clocksEvery200ms(link));
  link.peer(3, true, 1, std::nullopt);  // dropped
  link.run(9000ms, clocksEvery200ms(link));
  link.peer(3, true, 1, link.now());  // discovered again after the freeze
  link.run(2000ms, clocksEvery200ms(link));
  link.peer(3, true, 1, link.now());  // its new participant
  link.run(500ms, clocksEvery200ms(link));
  link.peer(3, false, 2, link.now() - 500ms);  // its pose
  link.run(120000ms, clocksEvery200ms(link));
  EXPECT_TRUE(link.reconnect_times.empty());
}

// While the world link is down (the world gone), a peer's silence does not count: once the world is back and
// its clocks come, the peer rule needs its whole twice-the-window again.
TEST(LinkWatch, APeersSilenceCountsOnlyWhileTheWorldLinkWorks) {
  FakeLink link;
  link.matched();
  link.clock();
  link.peer(2, true, 3, link.now());
  link.worldGone();
  link.run(60000ms);
  link.matched();
  link.run(19000ms, clocksEvery200ms(link));
  EXPECT_TRUE(link.reconnect_times.empty());
  link.run(2000ms, clocksEvery200ms(link));
  EXPECT_EQ(link.reconnect_times.size(), 1u);
}

// A peer link that is dead while the world hears this participant (the peer dropped it, not the world): made
// anew after twice the window, then backed off.
TEST(LinkWatch, ADeadPeerLinkIsMadeAnewAfterTwiceTheWindowThenBacksOff) {
  FakeLink link;
  link.matched();
  link.peer(2, false, 5, link.now());
  link.run(1000ms, clocksEvery200ms(link));
  link.peer(2, true, 5, link.now());  // the world lists newer poses from here on; none come
  link.on_reconnect = [&] {           // a new participant rediscovers the world at once and is matched
    link.matched();
  };
  link.run(100000ms, clocksEvery200ms(link));
  ASSERT_GE(link.reconnect_times.size(), 2u);
  EXPECT_NEAR(link.reconnect_times[0], 1.0 + 20.0, 0.3);
  EXPECT_NEAR(link.reconnect_times[1] - link.reconnect_times[0], 40.0, 0.3);
  // A peer that is not discovered at all is not a reason (it is gone; its keep-out grows instead).
  FakeLink other;
  other.matched();
  other.peer(2, true, 0, std::nullopt);
  other.run(200000ms, clocksEvery200ms(other));
  EXPECT_TRUE(other.reconnect_times.empty());
}

}  // namespace
}  // namespace swarm::agent
