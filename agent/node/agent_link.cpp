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
      barrier_(agent_id, scenario, [this](const std::string& why) { reject(why); }),
      samples_(agent_id, scenario.vehicle.rotor_speed_max),
      watch_(LinkWatch::Params{LinkWatch::windowFor(scenario.world.lost_agent_timeout_s)}) {
  for (const AgentSpec& a : scenario.agents) ids_.insert(a.id);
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

// Everything the readers hold goes to the barrier, which validates each sample once, in arrival order. The
// own ground truth and scan are read as the newest per key: in lockstep nothing newer can come before this
// agent has answered.
void AgentLink::feedBarrier() {
  for (const Clock& c : clock_->take()) {
    if (barrier_.clock(c)) watch_.clockArrived(std::chrono::steady_clock::now());
  }
  if (clock_realtime_) {
    for (const Clock& c : clock_realtime_->take()) {
      if (barrier_.clock(c)) watch_.clockArrived(std::chrono::steady_clock::now());
    }
  }
  if (const auto g = ground_truth_->latest(id_); g && g->header().seq() != fed_ground_truth_) {
    fed_ground_truth_ = g->header().seq();
    barrier_.groundTruth(*g);
  }
  if (const auto s = lidar_->latest(id_); s && s->header().seq() != fed_scan_) {
    fed_scan_ = s->header().seq();
    barrier_.scan(*s);
  }
  for (const Pose& p : peer_poses_->take()) barrier_.pose(p);
  for (const Path& p : peer_paths_->take()) barrier_.path(p);
  for (const Trajectory& t : peer_trajectories_->take()) barrier_.trajectory(t);
  for (const Priority& m : peer_priorities_->take()) barrier_.priority(m);
}

TickStatus AgentLink::waitTick(std::chrono::milliseconds timeout, TickInput& out) {
  TickStatus result = TickStatus::kTimeout;
  std::string waiting_for;  // what the barrier lacks, for the log
  // `channel`, `samples`: on returning false, what the barrier lacks first and how many samples that takes at least.
  auto ready = [&](int& channel, std::uint64_t& samples) {
    feedBarrier();
    TickBarrier::Lack lack;
    const TickBarrier::Result r = barrier_.next(out, lack);
    waiting_for = lack.why;
    samples = lack.samples;
    switch (lack.what) {
      case TickBarrier::Lack::What::kClock: channel = kClockChannel; break;
      case TickBarrier::Lack::What::kGroundTruth: channel = kGroundTruthChannel; break;
      case TickBarrier::Lack::What::kScan: channel = kLidarChannel; break;
      case TickBarrier::Lack::What::kPeers: channel = kPeerChannel; break;
    }
    if (r == TickBarrier::Result::kWaiting) return false;
    if (r == TickBarrier::Result::kEnded) {
      result = TickStatus::kEnded;
      return true;
    }
    // This agent joins (answers the waiting phase) only once it hears every live peer on the peer topics and
    // they hear it: the world starts the mission once all have joined, and from the first tick on each agent
    // waits for what its peers sent. A pair not matched by then (endpoint discovery, or the DDS Security
    // handshake, slow on a loaded host) would wait for each other until the world declared both lost.
    if (!out.running) {
      join_wait_ = unmatchedPeer();
      if (!join_wait_.empty()) {
        waiting_for = join_wait_;
        channel = kClockChannel;  // the world repeats the waiting tick: asked again at the next one
        samples = 1;
        return false;
      }
    }
    if (!first_tick_seen_) {
      first_tick_seen_ = true;
      if (const auto& previous = barrier_.previousProcess()) {
        samples_.continueAfter(*previous);
        spdlog::warn(
            "the world lists samples of a previous process of agent {} (pose {}, path {}, trajectory {}, "
            "priority {}): this one continues after them",
            id_, previous->pose, previous->path, previous->trajectory, previous->priority);
      }
    }
    result = TickStatus::kTick;
    return true;
  };
  // In slices, so that a barrier that does not open says what it is waiting for.
  constexpr auto kSlice = std::chrono::seconds(2);
  for (auto waited = std::chrono::milliseconds(0); waited < timeout; waited += kSlice) {
    const bool done = wakeup_.waitFor(ready, std::min<std::chrono::milliseconds>(kSlice, timeout - waited));
    if (barrier_.realtimeSeen() && !clock_realtime_) {
      clock_realtime_ = std::make_unique<dds::Reader<Clock>>(*participant_, clockOptions(&wakeup_, "swarm/clock/realtime"));
    }
    watchLink();
    if (done) return result;
    if (!waiting_for.empty()) {
      spdlog::warn("tick {} waits for {}", barrier_.waitingTick(), waiting_for);
    } else if (!join_wait_.empty()) {
      spdlog::warn("this agent joins the mission once it hears {}", join_wait_);
    } else if (barrier_.runningSeen()) {
      spdlog::warn("no clock from the world for {} s (is it gone?): nothing is sent until it is back",
                   std::chrono::duration_cast<std::chrono::seconds>(waited + kSlice).count());
    }
  }
  return TickStatus::kTimeout;
}

std::string AgentLink::unmatchedPeer() const {
  for (const TickBarrier::PeerTick& pt : barrier_.listedPeers()) {
    if (!pt.listed.live) continue;
    const std::string agent = "agent " + std::to_string(pt.id);
    const auto processes = participant_->processesNamed("swarm-agent-" + std::to_string(pt.id));
    if (processes.empty()) return agent + " (its participant is not discovered yet)";
    std::string lacking;
    for (const auto& process : processes) {  // a restarted peer's predecessor may linger within its lease
      lacking = !peer_poses_->matchedWith(process)          ? "its swarm/pose writer"
                : !peer_paths_->matchedWith(process)        ? "its swarm/path writer"
                : !peer_trajectories_->matchedWith(process) ? "its swarm/trajectory writer"
                : !peer_priorities_->matchedWith(process)   ? "its swarm/priority writer"
                : !pose_->matchedWith(process)              ? "its reader of this agent's swarm/pose"
                : !path_->matchedWith(process)              ? "its reader of this agent's swarm/path"
                : !trajectory_->matchedWith(process)        ? "its reader of this agent's swarm/trajectory"
                : !priority_->matchedWith(process)          ? "its reader of this agent's swarm/priority"
                                                            : "";
      if (lacking.empty()) break;
    }
    if (!lacking.empty()) {
      return agent + ": " + lacking +
             " (discovered, not matched yet: endpoint discovery or the DDS Security handshake)";
    }
  }
  return "";
}

void AgentLink::watchLink() {
  const auto now = std::chrono::steady_clock::now();
  if (now - watched_at_ < kWatchEvery) return;
  watched_at_ = now;
  const LinkWatch::WorldView world{participant_->presentSince("swarm-world"), clock_->matchedSince()};
  std::vector<LinkWatch::PeerView> peers;
  for (const TickBarrier::PeerTick& pt : barrier_.listedPeers()) {
    const PeerSamples* ps = barrier_.peer(pt.id);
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

void AgentLink::answer(const TickInput& tick, const TickOutput& o) {
  const auto counters = [this] {
    countDropped();
    return OwnSamples::Counters{rejected_, overflowed_, refused_, reconnects_};
  };
  bool fault = false;
  const ControlCommand c = samples_.answer(tick, o, [this](const auto& sample) { return send(sample); }, counters, fault);
  sendCommand(tick, c, fault);
}

template <class S>
bool AgentLink::write(dds::Writer<S>& writer, const char* topic, const S& sample) {
  if (writer.write(sample)) return true;
  ++refused_;
  spdlog::warn("{}: a sample was refused ({}); it is not announced", topic, writer.lastRefusal());
  return false;
}

bool AgentLink::send(const Pose& s) { return write(*pose_, "swarm/pose", s); }
bool AgentLink::send(const Path& s) { return write(*path_, "swarm/path", s); }
bool AgentLink::send(const Priority& s) { return write(*priority_, "swarm/priority", s); }
bool AgentLink::send(const Trajectory& s) { return write(*trajectory_, "swarm/trajectory", s); }
bool AgentLink::send(const Status& s) { return write(*status_, "swarm/status", s); }

// A sample the middleware refused is not announced in the next command (peers would wait for it forever in
// lockstep): the topic's announced version goes back to the last one sent.
template <class S>
bool AgentLink::publish(const S& sample) {
  if (send(sample)) return true;
  samples_.withdraw(sample);
  return false;
}

void AgentLink::sendCommand(const TickInput& tick, const std::array<double, 4>& rotor_speed, bool armed,
                            const std::optional<control::Reference>& setpoint) {
  bool fault = false;
  const ControlCommand c = samples_.command(tick, rotor_speed, armed, setpoint, fault);
  sendCommand(tick, c, fault);
}

void AgentLink::sendCommand(const TickInput& tick, const ControlCommand& c, bool fault) {
  if (fault && !faulted_) {
    faulted_ = true;
    spdlog::error("tick {}: the command is not finite; the world takes the vehicle over (failsafe)", tick.tick);
  }
  if (!control_->write(c)) {
    ++refused_;
    spdlog::warn("swarm/control: the command for tick {} was refused ({})", tick.tick, control_->lastRefusal());
  }
}

void AgentLink::publishPose(double stamp, const OwnState& e, double position_sigma) {
  publish(samples_.pose(stamp, e, position_sigma));
}

void AgentLink::publishStatus(double stamp, const StatusReport& r) {
  countDropped();
  publish(samples_.status(stamp, r, {rejected_, overflowed_, refused_}));
}

std::uint32_t AgentLink::publishPath(double stamp, const planning::SharedPath& path) {
  const Path p = samples_.path(stamp, path);
  return publish(p) ? p.version() : 0;
}

std::uint32_t AgentLink::publishPriority(double stamp, const planning::PriorityMessage& m) {
  const Priority p = samples_.priority(stamp, m);
  return publish(p) ? p.version() : 0;
}

std::uint32_t AgentLink::publishTrajectory(double stamp, const planning::SharedTrajectory& t) {
  const Trajectory p = samples_.trajectory(stamp, t);
  return publish(p) ? p.version() : 0;
}

}  // namespace swarm::agent
