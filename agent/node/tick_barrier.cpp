#include "agent/node/tick_barrier.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/scenario/scenario.hpp"
#include "idl/agent.h"
#include "idl/world.h"

namespace swarm::agent {
namespace {

// The own ground truth and scans kept: enough for samples fed a little ahead of the tick that needs them
// (a recording's order across writers is its recorder's arrival order).
constexpr std::size_t kGroundTruthKept = 32;
constexpr std::size_t kScansKept = 4;

ListedVersions listedOf(const AgentTick& a) {
  return {a.live(), a.pose_seq(), a.path_version(), a.trajectory_version(), a.priority_version()};
}

}  // namespace

TickBarrier::TickBarrier(std::uint32_t id, const Scenario& scenario, std::function<void(const std::string&)> reject)
    : id_(id), limits_(limitsOf(scenario)), reject_(std::move(reject)) {
  for (const AgentSpec& a : scenario.agents) {
    if (a.id != id) peers_.emplace_back(a.id, a.priority);
  }
}

PeerSamples* TickBarrier::peerSamples(std::uint32_t id) {
  auto it = std::find_if(peers_.begin(), peers_.end(), [&](const PeerSamples& s) { return s.id() == id; });
  return it == peers_.end() ? nullptr : &*it;
}

const PeerSamples* TickBarrier::peer(std::uint32_t id) const { return const_cast<TickBarrier*>(this)->peerSamples(id); }

PeerSamples* TickBarrier::sender(std::uint32_t id, const char* topic) {
  if (id == id_) return nullptr;  // our own, echoed by the middleware
  PeerSamples* ps = peerSamples(id);
  if (ps == nullptr)
    reject_(std::string(topic) + " from agent " + std::to_string(id) + ", which is not in the scenario");
  return ps;
}

bool TickBarrier::clock(const Clock& c) {
  if (const std::string why = checkClock(c, limits_); !why.empty()) {
    reject_(why);
    return false;
  }
  if (c.mode() == CLOCK_MODE_REALTIME) realtime_seen_ = true;
  std::uint64_t scan_seq = 0;
  ListedVersions own;
  std::vector<PeerTick> peers;
  for (const AgentTick& a : c.agents()) {
    if (a.agent_id() == id_) {
      scan_seq = a.scan_seq();
      own = listedOf(a);
    } else {
      peers.push_back({a.agent_id(), listedOf(a)});
    }
  }
  pending_.push_back({c.tick(), c.header().stamp(), c.dt(), c.mode() == CLOCK_MODE_LOCKSTEP,
                      static_cast<int>(c.phase()), scan_seq, own, std::move(peers)});
  return true;
}

bool TickBarrier::groundTruth(const GroundTruth& g) {
  // (A world started again with --resume numbers its samples afresh: only a repeat of the last one is ignored.)
  if (g.agent_id() != id_ || g.header().seq() == ground_truth_seq_) return false;
  ground_truth_seq_ = g.header().seq();
  OwnState own;
  if (const std::string why = checkGroundTruth(g, limits_, own); !why.empty()) {
    reject_(why);
    return false;
  }
  ground_truth_.push_back(own);
  while (ground_truth_.size() > kGroundTruthKept) ground_truth_.pop_front();
  return true;
}

bool TickBarrier::scan(const LidarScan& s) {
  if (s.agent_id() != id_ || (!scans_.empty() && s.header().seq() == scans_.back().seq)) return false;
  LidarScanData data;
  const std::string why = checkScan(s, limits_, data);
  if (!why.empty()) reject_(why);
  scans_.push_back({s.header().seq(), why.empty() ? std::optional<LidarScanData>(std::move(data)) : std::nullopt});
  while (scans_.size() > kScansKept) scans_.pop_front();
  return why.empty();
}

// Every sample is validated once, in arrival order, and filed by version (peer_samples.hpp): a rejected one
// is counted and filed as rejected, so a tick listing it falls back to the peer's previous valid sample.
template <class H, class V>
bool TickBarrier::file(H& history, std::uint64_t version, const std::string& problem, V&& value) {
  if (!problem.empty()) {
    reject_(problem);
    history.add(version, std::nullopt);
    return false;
  }
  return history.add(version, std::forward<V>(value));
}

bool TickBarrier::pose(const Pose& p) {
  PeerSamples* ps = sender(p.agent_id(), "swarm/pose");
  if (ps == nullptr || p.header().seq() <= ps->poses.received()) return false;
  PoseSample sample;
  const std::string problem = checkPose(p, sample);
  return file(ps->poses, p.header().seq(), problem, std::move(sample));
}

bool TickBarrier::path(const Path& p) {
  PeerSamples* ps = sender(p.agent_id(), "swarm/path");
  if (ps == nullptr || p.version() <= ps->paths.received()) return false;
  planning::SharedPath sample;
  const std::string problem = checkPath(p, sample);
  return file(ps->paths, p.version(), problem, std::move(sample));
}

bool TickBarrier::trajectory(const Trajectory& t) {
  PeerSamples* ps = sender(t.agent_id(), "swarm/trajectory");
  if (ps == nullptr || t.version() <= ps->trajectories.received()) return false;
  planning::SharedTrajectory sample;
  const std::string problem = checkTrajectory(t, sample);
  return file(ps->trajectories, t.version(), problem, std::move(sample));
}

bool TickBarrier::priority(const Priority& m) {
  PeerSamples* ps = sender(m.agent_id(), "swarm/priority");
  if (ps == nullptr || m.version() <= ps->priorities.received()) return false;
  const auto known = [this](std::uint32_t id) { return id == id_ || peer(id) != nullptr; };
  planning::PriorityMessage sample;
  const std::string problem = checkPriority(m, known, sample);
  return file(ps->priorities, m.version(), problem, std::move(sample));
}

// The world lists what this agent last announced. On a first start that is nothing; a restarted agent finds
// its previous process's versions there. Peers still hold those samples and take only newer ones, so the new
// process numbers its plans after them (TickInput::continue_after; its link numbers the rest).
void TickBarrier::firstTick(const ListedVersions& own) {
  first_tick_seen_ = true;
  if (first_process_) return;
  if (own.pose == 0 && own.path == 0 && own.trajectory == 0 && own.priority == 0) return;
  previous_process_ = own;
  continue_after_.path_version = static_cast<std::uint32_t>(own.path) + kRestartGap;
  continue_after_.trajectory_version = static_cast<std::uint32_t>(own.trajectory) + kRestartGap;
}

std::optional<OwnState> TickBarrier::groundTruthAt(double stamp) const {
  for (auto it = ground_truth_.rbegin(); it != ground_truth_.rend(); ++it) {
    if (std::abs(it->stamp - stamp) <= 1e-9) return *it;
  }
  return std::nullopt;
}

TickBarrier::Result TickBarrier::next(TickInput& out, Lack& lack) {
  lack = Lack{};
  if (pending_.empty()) return Result::kWaiting;
  // Two clock readers in realtime: in tick order (a stable sort, so a single reader's order stands).
  std::stable_sort(pending_.begin(), pending_.end(),
                   [](const PendingTick& a, const PendingTick& b) { return a.tick < b.tick; });
  // The world says it is over: nothing else matters.
  for (const PendingTick& p : pending_) {
    if (p.phase == PHASE_ENDED) return Result::kEnded;
  }
  const std::size_t pick = pickTick();
  if (pick == pending_.size()) {
    pending_.clear();
    return Result::kWaiting;
  }
  const PendingTick& p = pending_[pick];
  listed_ = p.peers;
  if (!first_tick_seen_) firstTick(p.own);
  // The barrier: the own ground truth of this tick (lockstep), or one no older than it (realtime).
  lack.what = Lack::What::kGroundTruth;
  const auto own = std::find_if(ground_truth_.rbegin(), ground_truth_.rend(), [&](const OwnState& g) {
    return p.lockstep ? std::abs(g.stamp - p.stamp) <= 1e-9 : g.stamp >= p.stamp - 1e-9;
  });
  if (own == ground_truth_.rend()) {
    lack.why = ground_truth_.empty() ? "the own ground truth" : "the own ground truth of this tick";
    return Result::kWaiting;
  }
  if (p.lockstep && !peersHeld(p, lack)) return Result::kWaiting;
  const bool running = p.phase == PHASE_RUNNING;
  std::optional<LidarScanData> scan;
  if (!takeScan(p, running, scan, lack)) return Result::kWaiting;
  peersFor(p, out);
  out.tick = p.tick;
  out.continue_after = continue_after_;
  out.time = p.stamp;
  out.dt = p.dt;
  out.lockstep = p.lockstep;
  out.running = running;
  out.own = *own;
  out.scan = std::move(scan);
  if (running) {
    last_tick_ = p.tick;
    have_tick_ = true;
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(pick) + 1);
  return Result::kTick;
}

// Which pending tick to act on: the next in order in lockstep, the newest in realtime; a waiting-phase clock
// only while it is the newest. pending_.size() when none.
std::size_t TickBarrier::pickTick() const {
  std::size_t pick = pending_.size();
  for (std::size_t i = 0; i < pending_.size(); ++i) {
    const PendingTick& p = pending_[i];
    // A waiting-phase clock is worth answering only while it is the newest: once anything newer is here,
    // the world has moved on and its ground truth with it.
    if (p.phase == PHASE_WAITING && i + 1 < pending_.size()) continue;
    const bool fresh = p.phase == PHASE_WAITING || !have_tick_ || p.tick > last_tick_;
    if (!fresh) continue;
    pick = i;
    if (p.lockstep) break;  // realtime: keep looking for a newer one
  }
  return pick;
}

// Lockstep: every live peer's pose, path, trajectory and priority sample the world listed for this tick.
bool TickBarrier::peersHeld(const PendingTick& p, Lack& lack) const {
  std::uint64_t lacking = 0;  // peers with something missing: each has at least one sample to come
  for (const PeerTick& pt : p.peers) {
    const PeerSamples* ps = peer(pt.id);
    if (ps == nullptr || !pt.listed.live) continue;
    const std::string missing = ps->missing(pt.listed);
    if (!missing.empty() && lacking++ == 0) lack.why = "agent " + std::to_string(pt.id) + ": " + missing;
  }
  if (lacking == 0) return true;
  lack.what = Lack::What::kPeers;
  lack.samples = lacking;
  return false;
}

// The own scan of this tick, into `scan` when a running tick takes it. While the world waits for agents to
// join, the scan cast at tick 0 must have arrived (the world repeats it only while waiting; the scan topic
// keeps no history for late readers) but is not handed over: the first running tick takes it, so the number of
// waiting ticks answered changes nothing. False while the tick must wait for it.
bool TickBarrier::takeScan(const PendingTick& p, bool running, std::optional<LidarScanData>& scan, Lack& lack) {
  if (p.scan_seq <= last_scan_seq_) return true;
  // Lockstep: the listed scan (the newest, as the world casts the next one only after this tick); realtime:
  // the newest.
  auto s = scans_.empty() ? scans_.end() : std::prev(scans_.end());
  if (p.lockstep) {
    const auto listed =
        std::find_if(scans_.begin(), scans_.end(), [&](const ScanEntry& e) { return e.seq == p.scan_seq; });
    if (listed != scans_.end()) s = listed;
  }
  // In realtime a running tick does not wait for a late scan (repairs on a lossy link): the control loop goes
  // on, and the scan is taken at the first tick after it has arrived.
  if ((s == scans_.end() || s->seq < p.scan_seq) && (p.lockstep || !running)) {
    lack.what = Lack::What::kScan;
    lack.why = "the own scan " + std::to_string(p.scan_seq);
    return false;
  }
  if (running && s != scans_.end() && s->seq > last_scan_seq_) {
    if (s->data) scan = std::move(*s->data);
    last_scan_seq_ = s->seq;
    scans_.erase(scans_.begin(), std::next(s));
  }
  return true;
}

// What the tick sees of its peers: exactly the listed versions in lockstep, the newest in realtime.
void TickBarrier::peersFor(const PendingTick& p, TickInput& out) {
  out.peers.clear();
  out.priority_messages.clear();
  for (PeerSamples& ps : peers_) {
    const auto listed =
        std::find_if(p.peers.begin(), p.peers.end(), [&](const PeerTick& t) { return t.id == ps.id(); });
    const bool live = listed == p.peers.end() || listed->listed.live;
    if (p.lockstep && listed != p.peers.end()) {
      const std::string skipped = ps.skipped(listed->listed);
      if (!skipped.empty() && live) {
        spdlog::warn("tick {}: agent {}'s {} never arrived (later ones did); this run may not replay exactly", p.tick,
                     ps.id(), skipped);
      }
      out.peers.push_back(ps.select(listed->listed, out.priority_messages));
    } else {
      out.peers.push_back(ps.selectNewest(live, out.priority_messages));
    }
  }
}

}  // namespace swarm::agent
