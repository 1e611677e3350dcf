#pragma once
// The agent's side of the lockstep barrier, with no DDS: it is fed the received samples (clock, the own
// ground truth and scans, the peers' poses, paths, trajectories and priority messages), validates each one
// once (sample_checks.hpp), and hands over a tick as a TickInput once everything the world's clock listed for
// it is held. AgentLink feeds it from its DDS readers; `swarm-agent --replay` feeds it from a recording, so a
// replayed tick is assembled by exactly the code that assembled the live one.
//
// Which tick: the newest waiting-phase repeat of tick 0 is answered; running ticks are taken in order in
// lockstep and the newest one in realtime. What a lockstep tick sees of its peers is exactly the versions the
// clock listed (peer_samples.hpp); in realtime it is the newest that arrived.

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agent/core/agent_core.hpp"
#include "agent/node/peer_samples.hpp"
#include "agent/node/sample_checks.hpp"

namespace swarm {
class Clock;
class GroundTruth;
class LidarScan;
class Pose;
class Path;
class Priority;
class Trajectory;
struct Scenario;
}  // namespace swarm

namespace swarm::agent {

// A restarted agent (same id, new process) finds its previous process's versions in the clock and numbers
// its own samples this far after them: what that process may have sent without announcing it (it died
// between its samples and its command) must read as older.
constexpr std::uint32_t kRestartGap = 1000;

class TickBarrier {
 public:
  // `reject(why)`: a sample that failed validation (counted and logged by the caller).
  TickBarrier(std::uint32_t id, const Scenario& scenario, std::function<void(const std::string&)> reject);

  // The samples as they arrive. Each returns false when the sample was refused or ignored (older than what
  // came before, another agent's, our own echoed).
  bool clock(const Clock& c);
  bool groundTruth(const GroundTruth& g);
  bool scan(const LidarScan& s);
  bool pose(const Pose& p);
  bool path(const Path& p);
  bool trajectory(const Trajectory& t);
  bool priority(const Priority& m);

  enum class Result { kTick, kEnded, kWaiting };
  // What a waiting barrier lacks first.
  struct Lack {
    enum class What { kClock, kGroundTruth, kScan, kPeers } what = What::kClock;
    std::uint64_t samples = 1;  // at least this many samples must still come
    std::string why;            // for the log ("" while no tick is waiting)
  };
  // The next tick to act on, when everything it lists is here; else what it waits for.
  Result next(TickInput& out, Lack& lack);

  // The tick a waiting barrier examines (for the log); 0 when none.
  std::uint64_t waitingTick() const { return pending_.empty() ? 0 : pending_.front().tick; }
  // Whether a running tick has been handed over.
  bool runningSeen() const { return have_tick_; }
  // Whether a realtime clock has been seen (the link then adds its best-effort clock reader).
  bool realtimeSeen() const { return realtime_seen_; }
  // The peers as the last tick examined lists them (the link's liveness rule).
  struct PeerTick {
    std::uint32_t id;
    ListedVersions listed;
  };
  const std::vector<PeerTick>& listedPeers() const { return listed_; }
  const PeerSamples* peer(std::uint32_t id) const;
  // The newest valid own ground truth fed with this stamp, among the last few.
  std::optional<OwnState> groundTruthAt(double stamp) const;
  // A replay that knows the process it replays was the agent's first: what the first clock it has lists as
  // this agent's is that process's own (the recording started after it had answered), not a previous one's.
  void firstProcess() { first_process_ = true; }
  // Set at the first tick when the clock lists samples of a previous process of this agent.
  const std::optional<ListedVersions>& previousProcess() const { return previous_process_; }

 private:
  struct PendingTick {
    std::uint64_t tick;
    double stamp;
    double dt;
    bool lockstep;
    int phase;               // swarm::MissionPhase
    std::uint64_t scan_seq;  // own scan listed for this tick
    ListedVersions own;      // what the world lists as announced by this agent
    std::vector<PeerTick> peers;
  };
  struct ScanEntry {
    std::uint64_t seq;
    std::optional<LidarScanData> data;  // empty: it failed validation
  };
  // The parts of next(), in the order it runs them.
  std::size_t pickTick() const;
  bool peersHeld(const PendingTick& p, Lack& lack) const;
  bool takeScan(const PendingTick& p, bool running, std::optional<LidarScanData>& scan, Lack& lack);
  void peersFor(const PendingTick& p, TickInput& out);
  PeerSamples* sender(std::uint32_t id, const char* topic);
  PeerSamples* peerSamples(std::uint32_t id);
  void firstTick(const ListedVersions& own);
  // Files one peer sample under `version`: accepted when `problem` is "", else rejected.
  template <class H, class V>
  bool file(H& history, std::uint64_t version, const std::string& problem, V&& value);

  std::uint32_t id_;
  SampleLimits limits_;
  std::function<void(const std::string&)> reject_;
  std::vector<PeerSamples> peers_;  // every other agent of the scenario, in scenario order
  std::vector<PendingTick> pending_;
  std::vector<PeerTick> listed_;
  std::deque<OwnState> ground_truth_;   // the own valid ground truth, oldest first (the last kGroundTruthKept)
  std::uint64_t ground_truth_seq_ = 0;  // the last one fed
  std::deque<ScanEntry> scans_;         // the own scans, oldest first (a few)
  std::uint64_t last_scan_seq_ = 0;     // handed over (or skipped) up to this one
  std::uint64_t last_tick_ = 0;
  bool have_tick_ = false;
  bool realtime_seen_ = false;
  bool first_tick_seen_ = false;
  bool first_process_ = false;
  std::optional<ListedVersions> previous_process_;
  TickInput::Versions continue_after_;
};

}  // namespace swarm::agent
