#include "agent/node/agent_link.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <utility>

#include "agent/node/sample_checks.hpp"
#include "common/dds/convert.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::agent {
namespace {

using dds::finite;
using dds::toEigen;
using dds::toIdl;

std::vector<Vec3> toIdl(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Vec3> out;
  out.reserve(points.size());
  for (const Eigen::Vector3d& p : points) out.push_back(dds::toIdl(p));
  return out;
}

void fillTiming(StageTiming& out, const TimingStats& s) {
  out.count(s.count());
  out.median_ms(s.quantileMs(0.5));
  out.p99_ms(s.quantileMs(0.99));
  out.max_ms(s.maxMs());
  out.total_ms(s.totalMs());
  std::array<std::uint32_t, 140> bins{};
  std::copy(s.bins().begin(), s.bins().end(), bins.begin());
  out.histogram(bins);
}

// A reader of the world's clock with the data_reader profile `profile` ("" for the topic's own).
// The barrier's Wakeup channels: waitTick sleeps until what it lacks can have come.
constexpr int kClockChannel = 1;
constexpr int kGroundTruthChannel = 2;
constexpr int kLidarChannel = 3;
constexpr int kPeerChannel = 4;
// How often the link asks whether its participant is dead (AgentLink::watchLink).
constexpr auto kWatchEvery = std::chrono::milliseconds(250);

dds::ReaderOptions clockOptions(Wakeup* wakeup, const std::string& profile) {
  dds::ReaderOptions o;
  o.queue_capacity = 1024;
  o.wakeup = wakeup;
  o.wake_channel = kClockChannel;
  o.pin = dds::WriterPin::kOneWriter;
  o.profile = profile;
  return o;
}

}  // namespace

AgentLink::AgentLink(const dds::DdsOptions& options, std::uint32_t agent_id, const Scenario& scenario)
    : id_(agent_id),
      options_(options.forAgents(scenario.agentIds()).as(dds::agentIdentity(agent_id))),
      watch_(LinkWatch::Params{LinkWatch::windowFor(scenario.world.lost_agent_timeout_s)}) {
  for (const AgentSpec& a : scenario.agents) {
    ids_.insert(a.id);
    if (a.id != agent_id) peers_.emplace_back(a.id, a.priority);
  }
  limits_ = limitsOf(scenario);
  connect();
}

void AgentLink::connect() {
  participant_ = std::make_unique<dds::Participant>(options_, "swarm-agent-" + std::to_string(id_));
  // The world's topics are the first world's alone, and each peer's samples the first process's that sent a
  // valid one under that peer's id (dds::WriterPin): another process's are dropped and counted. A restarted
  // peer is heard again once its previous process's lease has expired.
  clock_ = std::make_unique<dds::Reader<Clock>>(*participant_, clockOptions(&wakeup_, ""));
  dds::ReaderOptions own;
  own.only_key = id_;
  own.wakeup = &wakeup_;
  own.pin = dds::WriterPin::kOneWriter;
  own.wake_channel = kGroundTruthChannel;
  ground_truth_ = std::make_unique<dds::Reader<GroundTruth>>(*participant_, own);
  own.wake_channel = kLidarChannel;
  lidar_ = std::make_unique<dds::Reader<LidarScan>>(*participant_, own);
  dds::ReaderOptions peers;
  peers.queue_capacity = 4096;
  peers.wakeup = &wakeup_;
  peers.wake_channel = kPeerChannel;
  peers.pin = dds::WriterPin::kPerKey;
  // Only a valid sample under a peer's id claims it (garbage sent before the peer started must not lock it out).
  const auto peer_id = [ids = ids_, own = id_](std::uint32_t id) { return id != own && ids.count(id) > 0; };
  peer_poses_ = std::make_unique<dds::Reader<Pose>>(*participant_, peers, [peer_id](const Pose& p) {
    PoseSample out;
    return peer_id(p.agent_id()) && checkPose(p, out).empty();
  });
  // Every plan sample in order (not just the newest per key): each is validated once, and a flood of bad
  // samples on a peer's key cannot hide that peer's good ones from us.
  peer_paths_ = std::make_unique<dds::Reader<Path>>(*participant_, peers, [peer_id](const Path& p) {
    planning::SharedPath out;
    return peer_id(p.agent_id()) && checkPath(p, out).empty();
  });
  peer_trajectories_ = std::make_unique<dds::Reader<Trajectory>>(*participant_, peers, [peer_id](const Trajectory& t) {
    planning::SharedTrajectory out;
    return peer_id(t.agent_id()) && checkTrajectory(t, out).empty();
  });
  peer_priorities_ =
      std::make_unique<dds::Reader<Priority>>(*participant_, peers, [peer_id, ids = ids_](const Priority& m) {
        planning::PriorityMessage out;
        return peer_id(m.agent_id()) &&
               checkPriority(m, [&](std::uint32_t id) { return ids.count(id) > 0; }, out).empty();
      });
  // Everything this agent writes is in its partition, where readers take only its id (and where, in a secure
  // swarm, only its credentials may write).
  control_ = std::make_unique<dds::Writer<ControlCommand>>(*participant_, id_);
  pose_ = std::make_unique<dds::Writer<Pose>>(*participant_, id_);
  status_ = std::make_unique<dds::Writer<Status>>(*participant_, id_);
  path_ = std::make_unique<dds::Writer<Path>>(*participant_, id_);
  priority_ = std::make_unique<dds::Writer<Priority>>(*participant_, id_);
  trajectory_ = std::make_unique<dds::Writer<Trajectory>>(*participant_, id_);
  pose_->keepWritten();
  status_->keepWritten();
  path_->keepWritten();
  priority_->keepWritten();
  trajectory_->keepWritten();
  watch_.connected(std::chrono::steady_clock::now());
}

// Everything DDS goes and comes back new; what the link knows (pending ticks, peers' samples, sequence numbers)
// stays. Peers drop the old participant (it says goodbye) and discover the new one as a stranger: with DDS
// Security they authenticate it afresh. Its readers get the last samples again (the peers' topics and the
// ground truth keep them; the world repeats the waiting phase's tick and scan). Its writers write the last
// samples of the old ones again, with their versions: the world lists those versions, a peer that missed them
// waits for them, and the old writers' histories are gone (a peer that has them ignores them).
void AgentLink::reconnect() {
  const auto poses = pose_->written();
  const auto statuses = status_->written();
  const auto paths = path_->written();
  const auto priorities = priority_->written();
  const auto trajectories = trajectory_->written();
  countDropped();  // what the old readers dropped is counted before they go
  overflow_base_ = overflowed_;
  dropped_seen_.clear();
  clock_realtime_.reset();
  clock_.reset();
  ground_truth_.reset();
  lidar_.reset();
  peer_poses_.reset();
  peer_paths_.reset();
  peer_priorities_.reset();
  peer_trajectories_.reset();
  control_.reset();
  pose_.reset();
  status_.reset();
  path_.reset();
  priority_.reset();
  trajectory_.reset();
  participant_.reset();
  connect();
  ++reconnects_;
  std::size_t again = 0;
  const auto rewrite = [&again](auto& writer, const auto& samples) {
    for (const auto& sample : samples) again += writer->write(sample) ? 1 : 0;
  };
  rewrite(pose_, poses);
  rewrite(status_, statuses);
  rewrite(path_, paths);
  rewrite(priority_, priorities);
  rewrite(trajectory_, trajectories);
  spdlog::info("new DDS participant: {} sample(s) of the old one written again", again);
}

AgentLink::~AgentLink() = default;

void AgentLink::reject(const std::string& what) {
  ++rejected_;
  // The first few in full, then a reminder every thousand (a flood must not drown the log).
  if (rejected_ <= 10 || rejected_ % 1000 == 0) spdlog::warn("rejected sample #{}: {}", rejected_, what);
}

template <class R>
void AgentLink::countDropped(const R& reader, const char* topic) {
  for (const auto& [key, n] : reader.intruders()) {
    std::uint64_t& seen = dropped_seen_[std::string(topic) + " " + std::to_string(key)];
    if (n <= seen) continue;
    if (seen == 0) {
      spdlog::warn("{} samples for agent {} from a second process (the first one to write them owns them): dropped",
                   topic, key);
    }
    rejected_ += n - seen;
    seen = n;
  }
  for (const auto& [key, n] : reader.unknownIds()) {
    std::uint64_t& seen = dropped_seen_[std::string(topic) + " unknown " + std::to_string(key)];
    if (n <= seen) continue;
    if (seen == 0) spdlog::warn("{} samples for agent {}, which is not in the scenario: dropped", topic, key);
    rejected_ += n - seen;
    seen = n;
  }
  for (const auto& [key, n] : reader.foreign()) {
    std::uint64_t& seen = dropped_seen_[std::string(topic) + " foreign " + std::to_string(key)];
    if (n <= seen) continue;
    if (seen == 0) {
      spdlog::warn("{} samples under agent {}'s id written in another agent's partition: dropped", topic, key);
    }
    rejected_ += n - seen;
    seen = n;
  }
  std::uint64_t& seen = dropped_seen_[std::string(topic) + " malformed"];
  if (const std::uint64_t n = reader.malformed(); n > seen) {
    if (seen == 0) spdlog::warn("{} samples that do not decode: dropped", topic);
    rejected_ += n - seen;
    seen = n;
  }
}

void AgentLink::countDropped() {
  const std::uint64_t overflowed = overflow_base_ + clock_->overflowed() +
                                   (clock_realtime_ ? clock_realtime_->overflowed() : 0) + peer_poses_->overflowed() +
                                   peer_paths_->overflowed() + peer_trajectories_->overflowed() +
                                   peer_priorities_->overflowed();
  if (overflowed > overflowed_) {
    spdlog::warn("{} received samples pushed out of a full reader queue so far", overflowed);
    overflowed_ = overflowed;
  }
  countDropped(*clock_, "swarm/clock");
  if (clock_realtime_) countDropped(*clock_realtime_, "swarm/clock (best effort)");
  countDropped(*ground_truth_, "swarm/ground_truth");
  countDropped(*lidar_, "swarm/lidar");
  countDropped(*peer_poses_, "swarm/pose");
  countDropped(*peer_paths_, "swarm/path");
  countDropped(*peer_trajectories_, "swarm/trajectory");
  countDropped(*peer_priorities_, "swarm/priority");
}

PeerSamples* AgentLink::peer(std::uint32_t id) {
  auto it = std::find_if(peers_.begin(), peers_.end(), [&](const PeerSamples& s) { return s.id() == id; });
  return it == peers_.end() ? nullptr : &*it;
}

PeerSamples* AgentLink::sender(std::uint32_t id, const char* topic) {
  if (id == id_) return nullptr;  // our own, echoed by the middleware
  PeerSamples* ps = peer(id);
  if (ps == nullptr)
    reject(std::string(topic) + " from agent " + std::to_string(id) + ", which is not in the scenario");
  return ps;
}

// Every sample is validated once, in arrival order, and filed by version (peer_samples.hpp): a rejected one
// is counted and filed as rejected, so a tick listing it falls back to the peer's previous valid sample.
void AgentLink::takePeerSamples() {
  // Files one sample of `peer` under `version`: accepted when `check` finds nothing wrong, else counted and
  // filed as rejected.
  auto file = [this](auto& history, std::uint64_t version, const std::string& problem, auto&& value) {
    if (!problem.empty()) {
      reject(problem);
      history.add(version, std::nullopt);
    } else {
      history.add(version, std::move(value));
    }
  };
  for (const Pose& p : peer_poses_->take()) {
    PeerSamples* ps = sender(p.agent_id(), "swarm/pose");
    if (ps == nullptr || p.header().seq() <= ps->poses.received()) continue;
    PoseSample sample;
    file(ps->poses, p.header().seq(), checkPose(p, sample), sample);
  }
  for (const Path& p : peer_paths_->take()) {
    PeerSamples* ps = sender(p.agent_id(), "swarm/path");
    if (ps == nullptr || p.version() <= ps->paths.received()) continue;
    planning::SharedPath sample;
    file(ps->paths, p.version(), checkPath(p, sample), sample);
  }
  for (const Trajectory& t : peer_trajectories_->take()) {
    PeerSamples* ps = sender(t.agent_id(), "swarm/trajectory");
    if (ps == nullptr || t.version() <= ps->trajectories.received()) continue;
    planning::SharedTrajectory sample;
    file(ps->trajectories, t.version(), checkTrajectory(t, sample), sample);
  }
  const auto known = [this](std::uint32_t id) { return id == id_ || peer(id) != nullptr; };
  for (const Priority& m : peer_priorities_->take()) {
    PeerSamples* ps = sender(m.agent_id(), "swarm/priority");
    if (ps == nullptr || m.version() <= ps->priorities.received()) continue;
    planning::PriorityMessage sample;
    file(ps->priorities, m.version(), checkPriority(m, known, sample), sample);
  }
}

TickStatus AgentLink::waitTick(std::chrono::milliseconds timeout, TickInput& out) {
  TickStatus result = TickStatus::kTimeout;
  std::string waiting_for;  // what the barrier lacks, for the log
  // `channel`, `samples`: on returning false, what the barrier lacks first and how many samples that takes at least.
  auto ready = [&](int& channel, std::uint64_t& samples) {
    waiting_for.clear();
    channel = kClockChannel;
    samples = 1;
    std::vector<Clock> clocks = clock_->take();
    if (clock_realtime_) {
      for (Clock& c : clock_realtime_->take()) clocks.push_back(std::move(c));
    }
    for (const Clock& c : clocks) {
      if (const std::string why = checkClock(c, limits_); !why.empty()) {
        reject(why);
        continue;
      }
      if (c.mode() == CLOCK_MODE_REALTIME) realtime_clock_seen_ = true;
      watch_.clockArrived(std::chrono::steady_clock::now());
      std::uint64_t scan_seq = 0;
      ListedVersions own_listed;
      std::vector<PeerTick> peer_ticks;
      for (const AgentTick& a : c.agents()) {
        if (a.agent_id() == id_) {
          scan_seq = a.scan_seq();
          own_listed = {a.live(), a.pose_seq(), a.path_version(), a.trajectory_version(), a.priority_version()};
        } else {
          peer_ticks.push_back(
              {a.agent_id(), {a.live(), a.pose_seq(), a.path_version(), a.trajectory_version(), a.priority_version()}});
        }
      }
      pending_.push_back({c.tick(), c.header().stamp(), c.dt(), c.mode() == CLOCK_MODE_LOCKSTEP,
                          static_cast<int>(c.phase()), scan_seq, own_listed, std::move(peer_ticks)});
    }
    if (pending_.empty()) return false;
    // Two readers in realtime: in tick order (a stable sort, so a single reader's order stands).
    std::stable_sort(pending_.begin(), pending_.end(),
                     [](const PendingTick& a, const PendingTick& b) { return a.tick < b.tick; });
    // The world says it is over: nothing else matters.
    for (const PendingTick& p : pending_) {
      if (p.phase == PHASE_ENDED) {
        result = TickStatus::kEnded;
        return true;
      }
    }
    // Which tick to act on: the newest waiting-phase repeat of tick 0 is answered; running ticks are taken in
    // order in lockstep, and the newest one in realtime (a slow agent falls behind, as on hardware).
    std::size_t pick = pending_.size();
    for (std::size_t i = 0; i < pending_.size(); ++i) {
      const PendingTick& p = pending_[i];
      // A waiting-phase clock is worth answering only while it is the newest: once anything newer is here,
      // the world has moved on and its ground truth with it.
      if (p.phase == PHASE_WAITING && i + 1 < pending_.size()) continue;
      const bool fresh = p.phase == PHASE_WAITING || !have_tick_ || p.tick > last_tick_;
      if (!fresh) continue;
      if (p.lockstep) {
        pick = i;
        break;
      }
      pick = i;  // realtime: keep looking for a newer one
    }
    if (pick == pending_.size()) {
      pending_.clear();
      return false;
    }
    const PendingTick p = pending_[pick];
    listed_ = p.peers;
    if (!first_tick_seen_) continueAfterPreviousProcess(p.own);
    // The barrier: the own ground truth of this tick, and the scan the world listed for it.
    const auto g = ground_truth_->latest(id_);
    channel = kGroundTruthChannel;
    if (!g) {
      waiting_for = "the own ground truth";
      return false;
    }
    OwnState own;
    if (g->header().seq() == bad_ground_truth_seq_) return false;  // rejected (and counted) already
    if (const std::string why = checkGroundTruth(*g, limits_, own); !why.empty()) {
      reject(why);
      bad_ground_truth_seq_ = g->header().seq();
      return false;
    }
    if (p.lockstep ? std::abs(own.stamp - p.stamp) > 1e-9 : own.stamp < p.stamp - 1e-9) {
      waiting_for = "the own ground truth of this tick";
      return false;
    }
    // Lockstep: every live peer's pose, path, trajectory and priority sample the world listed for this tick.
    takePeerSamples();
    if (p.lockstep) {
      std::uint64_t lacking = 0;  // peers with something missing: each has at least one sample to come
      for (const PeerTick& pt : p.peers) {
        const PeerSamples* ps = peer(pt.id);
        if (ps == nullptr || !pt.listed.live) continue;
        const std::string missing = ps->missing(pt.listed);
        if (!missing.empty()) {
          if (lacking++ == 0) waiting_for = "agent " + std::to_string(pt.id) + ": " + missing;
        }
      }
      if (lacking > 0) {
        channel = kPeerChannel;
        samples = lacking;
        return false;
      }
    }
    // The own scan of this tick. While the world waits for agents to join, the scan cast at tick 0 must have
    // arrived (the world repeats it only while waiting; the scan topic keeps no history for late readers)
    // but is not handed over: the first running tick takes it, so the number of waiting ticks answered
    // changes nothing.
    const bool running = p.phase == PHASE_RUNNING;
    std::optional<LidarScanData> scan;
    if (p.scan_seq > last_scan_seq_) {
      const auto s = lidar_->latest(id_);
      // In realtime a running tick does not wait for a late scan (repairs on a lossy link): the control loop
      // goes on, and the scan is taken at the first tick after it has arrived.
      if ((!s || s->header().seq() < p.scan_seq) && (p.lockstep || !running)) {
        waiting_for = "the own scan " + std::to_string(p.scan_seq);
        channel = kLidarChannel;
        return false;
      }
      if (running && s && s->header().seq() > last_scan_seq_) {
        LidarScanData data;
        if (const std::string why = checkScan(*s, limits_, data); why.empty()) {
          scan = std::move(data);
        } else {
          reject(why);
        }
        last_scan_seq_ = s->header().seq();
      }
    }
    // What the tick sees of its peers: exactly the listed versions in lockstep, the newest in realtime.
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
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(pick) + 1);
    out.tick = p.tick;
    out.continue_after = continue_after_;
    out.time = p.stamp;
    out.dt = p.dt;
    out.lockstep = p.lockstep;
    out.running = running;
    out.own = own;
    out.scan = std::move(scan);
    if (running) {
      last_tick_ = p.tick;
      have_tick_ = true;
    }
    result = TickStatus::kTick;
    return true;
  };
  // In slices, so that a barrier that does not open says what it is waiting for.
  constexpr auto kSlice = std::chrono::seconds(2);
  for (auto waited = std::chrono::milliseconds(0); waited < timeout; waited += kSlice) {
    const bool done = wakeup_.waitFor(ready, std::min<std::chrono::milliseconds>(kSlice, timeout - waited));
    if (realtime_clock_seen_ && !clock_realtime_) {
      clock_realtime_ = std::make_unique<dds::Reader<Clock>>(*participant_, clockOptions(&wakeup_, "swarm/clock/realtime"));
    }
    watchLink();
    if (done) return result;
    if (!waiting_for.empty()) {
      spdlog::warn("tick {} waits for {}", pending_.empty() ? 0 : pending_.front().tick, waiting_for);
    } else if (have_tick_) {
      spdlog::warn("no clock from the world for {} s (is it gone?): nothing is sent until it is back",
                   std::chrono::duration_cast<std::chrono::seconds>(waited + kSlice).count());
    }
  }
  return TickStatus::kTimeout;
}

void AgentLink::watchLink() {
  const auto now = std::chrono::steady_clock::now();
  if (now - watched_at_ < kWatchEvery) return;
  watched_at_ = now;
  const LinkWatch::WorldView world{participant_->presentSince("swarm-world"), clock_->matchedSince()};
  std::vector<LinkWatch::PeerView> peers;
  for (const PeerTick& pt : listed_) {
    const PeerSamples* ps = peer(pt.id);
    if (ps == nullptr) continue;
    const std::uint64_t got = ps->poses.received();
    peers.push_back({pt.id, pt.listed.live && pt.listed.pose > got, got,
                     participant_->presentSince("swarm-agent-" + std::to_string(pt.id))});
  }
  const LinkWatch::Verdict v = watch_.check(now, world, peers);
  if (!v.reconnect) return;
  spdlog::warn(
      "{}: this agent's DDS participant is taken to be dead in its peers' discovery; starting a new one "
      "(the world rule's window is now {} s)",
      v.why, std::chrono::duration_cast<std::chrono::seconds>(watch_.worldWindow()).count());
  reconnect();
}

// The world lists what this agent last announced. On a first start that is nothing; a restarted agent
// (same id, new process) finds its previous process's versions there. Peers still hold those samples and take
// only newer ones, so the new process numbers its samples after them, with a gap for what the previous
// process may have sent without announcing it (it died between its samples and its command). Until the new
// process sends, it announces what the world listed (which peers hold).
void AgentLink::continueAfterPreviousProcess(const ListedVersions& own) {
  first_tick_seen_ = true;
  if (own.pose == 0 && own.path == 0 && own.trajectory == 0 && own.priority == 0) return;
  constexpr std::uint32_t kGap = 1000;
  pose_seq_ = own.pose;
  path_version_ = static_cast<std::uint32_t>(own.path);
  trajectory_version_ = static_cast<std::uint32_t>(own.trajectory);
  priority_version_ = static_cast<std::uint32_t>(own.priority);
  pose_floor_ = own.pose + kGap;
  priority_floor_ = priority_version_ + kGap;
  continue_after_.path_version = path_version_ + kGap;
  continue_after_.trajectory_version = trajectory_version_ + kGap;
  spdlog::warn(
      "the world lists samples of a previous process of agent {} (pose {}, path {}, trajectory {}, "
      "priority {}): this one continues after them",
      id_, own.pose, own.path, own.trajectory, own.priority);
}

void AgentLink::answer(const TickInput& tick, const TickOutput& o) {
  // A pose is stamped with the time of the state it describes: in realtime the own ground truth can be newer
  // than the tick being answered (in lockstep the two are the same).
  if (o.share_pose) publishPose(o.estimate.stamp, o.estimate, o.position_sigma);
  if (o.path) publishPath(tick.time, *o.path);
  for (const planning::PriorityMessage& m : o.messages) publishPriority(tick.time, m);
  if (o.trajectory) publishTrajectory(tick.time, *o.trajectory);
  if (o.status) publishStatus(tick.time, *o.status);
  sendCommand(tick, o.rotor_speed, o.armed, o.setpoint);
}

// A sample the middleware refused is not announced in the next command (peers would wait for it forever in
// lockstep): the topic's announced version goes back to the last one sent. Returns 0.
template <class V>
std::uint32_t AgentLink::unsent(const char* topic, const std::string& why, V& announced, V previous) {
  ++refused_;
  spdlog::warn("{}: a sample was refused ({}); it is not announced", topic, why);
  announced = previous;
  return 0;
}

void AgentLink::sendCommand(const TickInput& tick, const std::array<double, 4>& rotor_speed, bool armed,
                            const std::optional<control::Reference>& setpoint) {
  ControlCommand c;
  c.agent_id(id_);
  c.header().stamp(tick.time);
  c.header().seq(++command_seq_);
  c.tick(tick.tick);
  // Rotor speeds are clamped to what the motors can do. A non-finite one is a fault of this agent: it goes out
  // as it is, and the world flies the vehicle's failsafe (never a silent "motors off").
  std::array<double, 4> w;
  for (std::size_t i = 0; i < 4; ++i) {
    w[i] = std::isfinite(rotor_speed[i]) ? std::clamp(rotor_speed[i], 0.0, limits_.rotor_speed_max) : rotor_speed[i];
    if (!std::isfinite(w[i]) && !faulted_) {
      faulted_ = true;
      spdlog::error(
          "tick {}: the controller produced a non-finite rotor speed; the world takes the vehicle over "
          "(failsafe)",
          tick.tick);
    }
  }
  c.rotor_speed(w);
  c.armed(armed);
  if (setpoint) {
    const control::Reference& r = *setpoint;
    c.kind(COMMAND_SETPOINT);
    c.rotor_speed({0.0, 0.0, 0.0, 0.0});
    c.setpoint().time(tick.time);
    c.setpoint().position(toIdl(r.position));
    c.setpoint().velocity(toIdl(r.velocity));
    c.setpoint().acceleration(toIdl(r.acceleration));
    c.setpoint().jerk(toIdl(r.jerk));
    c.setpoint().yaw(r.yaw);
    c.setpoint().yaw_rate(r.yaw_rate);
    const bool finite = r.position.allFinite() && r.velocity.allFinite() && r.acceleration.allFinite() &&
                        r.jerk.allFinite() && std::isfinite(r.yaw) && std::isfinite(r.yaw_rate);
    if (!finite && !faulted_) {
      faulted_ = true;
      spdlog::error("tick {}: the reference is not finite; the world takes the vehicle over (failsafe)", tick.tick);
    }
  }
  c.status_version(status_version_);
  c.path_version(path_version_);
  c.trajectory_version(trajectory_version_);
  c.priority_version(priority_version_);
  c.pose_seq(pose_seq_);
  if (!control_->write(c)) {
    ++refused_;
    spdlog::warn("swarm/control: the command for tick {} was refused ({})", tick.tick, control_->lastRefusal());
  }
}

void AgentLink::publishPose(double stamp, const OwnState& e, double position_sigma) {
  Pose p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  const std::uint64_t previous = std::exchange(pose_seq_, std::max(pose_seq_, pose_floor_) + 1);
  p.header().seq(pose_seq_);
  p.position(toIdl(e.position));
  p.velocity(toIdl(e.velocity));
  p.orientation(toIdl(e.orientation));
  p.position_sigma(position_sigma);
  if (!pose_->write(p)) unsent("swarm/pose", pose_->lastRefusal(), pose_seq_, previous);
}

void AgentLink::publishStatus(double stamp, const StatusReport& r) {
  Status s;
  s.agent_id(id_);
  s.header().stamp(stamp);
  s.header().seq(++status_seq_);
  s.version(++status_version_);
  s.state(static_cast<AgentState>(r.state));
  s.goal_reached(r.goal_reached);
  s.distance_to_goal(r.distance_to_goal);
  s.detail(r.detail.substr(0, 128));
  fillTiming(s.mapping(), r.mapping);
  fillTiming(s.frontend(), r.frontend);
  fillTiming(s.backend(), r.backend);
  fillTiming(s.control(), r.control);
  countDropped();
  s.rejected_samples(static_cast<std::uint32_t>(rejected_));
  s.overflowed_samples(static_cast<std::uint32_t>(overflowed_));
  s.refused_writes(static_cast<std::uint32_t>(refused_));
  s.replans(static_cast<std::uint32_t>(r.replans));
  if (!status_->write(s)) {
    unsent("swarm/status", status_->lastRefusal(), status_version_, status_version_ - 1);
    --status_seq_;
  }
}

std::uint32_t AgentLink::publishPath(double stamp, const planning::SharedPath& path) {
  Path p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  p.header().seq(++path_seq_);
  if (path.version <= path_version_) throw std::logic_error("swarm/path versions must increase");
  const std::uint32_t previous = std::exchange(path_version_, path.version);
  p.version(path.version);
  p.priority(path.priority);
  p.altitude(path.altitude);
  p.waypoints(toIdl(path.waypoints));
  p.goal(dds::toIdl(path.goal));
  p.reaches_goal(path.reaches_goal);
  if (!path_->write(p)) return unsent("swarm/path", path_->lastRefusal(), path_version_, previous);
  return path_version_;
}

std::uint32_t AgentLink::publishPriority(double stamp, const planning::PriorityMessage& m) {
  Priority p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  p.header().seq(++priority_seq_);
  const std::uint32_t previous = std::exchange(priority_version_, std::max(priority_version_, priority_floor_) + 1);
  p.version(priority_version_);
  p.level(m.level);
  p.kind(static_cast<PriorityKind>(m.kind));
  p.target_agent_id(m.target);
  p.conflict_path_version(m.conflict_path_version);
  p.escalation(m.escalation);
  p.reason(m.reason.substr(0, 128));
  if (!priority_->write(p)) return unsent("swarm/priority", priority_->lastRefusal(), priority_version_, previous);
  return priority_version_;
}

std::uint32_t AgentLink::publishTrajectory(double stamp, const planning::SharedTrajectory& t) {
  Trajectory p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  p.header().seq(++trajectory_seq_);
  if (t.version <= trajectory_version_) throw std::logic_error("swarm/trajectory versions must increase");
  const std::uint32_t previous = std::exchange(trajectory_version_, t.version);
  p.version(t.version);
  p.path_version(t.path_version);
  p.order(static_cast<std::uint32_t>(t.spline.order()));
  p.start_time(t.spline.startTime());
  p.knot_interval(t.spline.knotInterval());
  p.control_points(toIdl(t.spline.controlPoints()));
  p.emergency(t.emergency);
  if (!trajectory_->write(p))
    return unsent("swarm/trajectory", trajectory_->lastRefusal(), trajectory_version_, previous);
  return trajectory_version_;
}

}  // namespace swarm::agent
