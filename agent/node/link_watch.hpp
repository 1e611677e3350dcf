#pragma once
// When an agent's DDS participant is dead to the rest of the swarm, so that it must make a new one
// (AgentLink::reconnect). No DDS here: AgentLink feeds it what discovery and its readers saw, with the time,
// and a test feeds it the same with a fake clock.
//
// Why a participant goes dead: a peer that heard nothing from it within its lease (the process was stopped,
// starved or cut off for that long) drops it and, when it speaks again, discovers it anew. With DDS Security,
// Fast DDS 2.9 authenticates such a participant again only if it dropped the peer too; otherwise it ignores the
// new handshake (it still holds the peer as authenticated) and the two never talk again, while both stay
// discovered. Plain DDS matches them again by itself.
//
// What proves it:
// - the world link is dead when this participant's clock reader is matched with a writer (the match this side
//   still holds) and no clock has come for a whole window, counted from the newest of: the last clock, the
//   making of this participant, the world's discovery and the reader's newest match. The world writes a clock
//   at least every 200 ms while it waits for agents and at every tick while it runs; in lockstep a tick can wait
//   at most `lost_agent_timeout_s` for a silent agent, so the window is at least twice that (and twice the
//   window before the process's first clock ever: a whole swarm may be authenticating at once). A clock that
//   comes proves the world hears this participant, whatever else the barrier lacks;
// - a peer link is dead when the world link works (a clock came within the window), the world lists a newer pose
//   of a live peer than any that came here, that peer is discovered, and no new pose of it has come for twice the
//   window (counted from the newest of: its last new pose, its discovery, the making of this participant and
//   the last time the world link was down). Twice, because the side that went dead (the frozen one) also lost
//   its world link and makes a new participant within one window: a peer that was never frozen then hears it
//   again and never has to reconnect.
// A fallback, not a proof: the mirror case, where this side dropped the world and the world did not drop it,
// leaves the clock reader unmatched while the world is discovered again. After three windows of that (slow
// discovery is not yet dead discovery) the participant is made anew too.
// Being slow is not being dead: a late clock or a late pose is progress. A world that is not discovered is not
// waited for this way (it is gone; a new one gets its window from its discovery on).
//
// The window doubles after each reconnect that brought no progress (10, 20, 40, 80 s by default), so that a new
// participant on a slow host has time to be matched: the world rules' progress is a clock, a peer rule's a new
// pose of that peer (each peer has its own count).

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace swarm::agent {

class LinkWatch {
 public:
  using Time = std::chrono::steady_clock::time_point;
  using Duration = std::chrono::steady_clock::duration;

  struct Params {
    Duration window = std::chrono::seconds(10);  // silence that proves a dead world link; peers: twice [s]
    int max_doublings = 3;                       // the window doubles after a fruitless reconnect, at most this
                                                 // often (0-6)
  };

  // What discovery says of the world, read when the rule is asked.
  struct WorldView {
    std::optional<Time> discovered;     // since when the world's participant is discovered (newest), if it is
    std::optional<Time> clock_matched;  // since when the clock reader has its newest writer matched, if it has one
  };
  // A peer as the newest clock lists it, and what came here of it.
  struct PeerView {
    std::uint32_t id = 0;
    bool behind = false;             // the world lists it live with a newer pose than any received here
    std::uint64_t received = 0;      // the newest pose received from it
    std::optional<Time> discovered;  // since when its participant is discovered (newest), if it is
  };

  struct Verdict {
    bool reconnect = false;
    std::string why;  // for the log, when reconnect
  };

  // The window of silence that proves a dead world link for a swarm whose world waits `lost_agent_timeout_s`
  // for a silent agent in lockstep: at least 10 s, and at least twice that wait.
  static Duration windowFor(double lost_agent_timeout_s);

  LinkWatch();
  explicit LinkWatch(Params params);

  // A participant was made (the first one, or anew).
  void connected(Time now);
  // A valid clock sample arrived on the participant.
  void clockArrived(Time now);
  // Whether the participant is dead to the world or to a peer (and so must be made anew), at `now`.
  Verdict check(Time now, const WorldView& world, const std::vector<PeerView>& peers);

  // The world rule's current window (it doubles after each fruitless reconnect).
  Duration worldWindow() const { return window(world_doublings_); }

 private:
  Duration window(int doublings) const;

  struct PeerProgress {
    std::uint64_t received = 0;  // the newest pose received
    Time since;                  // when that changed, or the rule was last not armed for this peer
    int doublings = 0;           // reconnects for this peer's silence since it was last heard
  };

  Params params_;
  Time connected_at_{};
  std::optional<Time> last_clock_;  // on this participant
  bool ever_clocked_ = false;       // a clock came on any participant of this process
  int world_doublings_ = 0;         // reconnects by the world rules since the last clock
  std::map<std::uint32_t, PeerProgress> progress_;
};

}  // namespace swarm::agent
