#include "agent/node/agent_link.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/dds/convert.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::agent {
namespace {

using dds::finite;
using dds::toEigen;
using dds::toIdl;

constexpr std::size_t kMaxRays = 4'000'000;
constexpr std::size_t kMaxAgentsInClock = 4096;
constexpr std::size_t kMaxWaypoints = 10'000;
constexpr std::size_t kMaxControlPoints = 10'000;
constexpr double kMaxCoordinate = 1e6;  // [m]: anything farther is not a place in a mission

bool sanePoints(const std::vector<Vec3>& points) {
  return std::all_of(points.begin(), points.end(), [](const Vec3& p) {
    return finite(p) && std::abs(p.x()) < kMaxCoordinate && std::abs(p.y()) < kMaxCoordinate &&
           std::abs(p.z()) < kMaxCoordinate;
  });
}

std::vector<Eigen::Vector3d> toEigen(const std::vector<Vec3>& points) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(points.size());
  for (const Vec3& p : points) out.push_back(dds::toEigen(p));
  return out;
}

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

}  // namespace

AgentLink::AgentLink(const dds::DdsOptions& options, std::uint32_t agent_id, double rotor_speed_max,
                     const std::vector<Member>& members)
    : id_(agent_id), rotor_speed_max_(rotor_speed_max) {
  for (const Member& m : members) {
    if (m.id != agent_id) peers_.emplace_back(m.id, m.priority);
  }
  participant_ = std::make_unique<dds::Participant>(options, "swarm-agent-" + std::to_string(agent_id));
  // The world's topics are the first world's alone (dds::WriterPin). Peers' topics are not pinned: a process
  // that wrote first under a peer's id (before the peer had started) would lock the peer out; their samples
  // are validated one by one instead.
  dds::ReaderOptions clock_options;
  clock_options.queue_capacity = 1024;
  clock_options.wakeup = &wakeup_;
  clock_options.pin = dds::WriterPin::kOneWriter;
  clock_ = std::make_unique<dds::Reader<Clock>>(*participant_, clock_options);
  dds::ReaderOptions own;
  own.only_key = agent_id;
  own.wakeup = &wakeup_;
  own.pin = dds::WriterPin::kOneWriter;
  ground_truth_ = std::make_unique<dds::Reader<GroundTruth>>(*participant_, own);
  lidar_ = std::make_unique<dds::Reader<LidarScan>>(*participant_, own);
  dds::ReaderOptions peers;
  peers.queue_capacity = 4096;
  peers.wakeup = &wakeup_;
  peer_poses_ = std::make_unique<dds::Reader<Pose>>(*participant_, peers);
  // Every plan sample in order (not just the newest per key): each is validated once, and a flood of bad
  // samples on a peer's key cannot hide that peer's good ones from us.
  peer_paths_ = std::make_unique<dds::Reader<Path>>(*participant_, peers);
  peer_trajectories_ = std::make_unique<dds::Reader<Trajectory>>(*participant_, peers);
  peer_priorities_ = std::make_unique<dds::Reader<Priority>>(*participant_, peers);
  control_ = std::make_unique<dds::Writer<ControlCommand>>(*participant_);
  pose_ = std::make_unique<dds::Writer<Pose>>(*participant_);
  status_ = std::make_unique<dds::Writer<Status>>(*participant_);
  path_ = std::make_unique<dds::Writer<Path>>(*participant_);
  priority_ = std::make_unique<dds::Writer<Priority>>(*participant_);
  trajectory_ = std::make_unique<dds::Writer<Trajectory>>(*participant_);
}

AgentLink::~AgentLink() = default;

std::vector<AgentLink::Member> AgentLink::membersOf(const Scenario& scenario) {
  std::vector<Member> out;
  for (const AgentSpec& a : scenario.agents) out.push_back({a.id, a.priority});
  return out;
}

void AgentLink::reject(const std::string& what) {
  ++rejected_;
  // The first few in full, then a reminder every thousand (a flood must not drown the log).
  if (rejected_ <= 10 || rejected_ % 1000 == 0) spdlog::warn("rejected sample #{}: {}", rejected_, what);
}

template <class R>
void AgentLink::countIntruders(const R& reader, const char* topic) {
  for (const auto& [key, n] : reader.intruders()) {
    std::uint64_t& seen = intruders_seen_[std::string(topic) + " " + std::to_string(key)];
    if (n <= seen) continue;
    if (seen == 0) {
      spdlog::warn("{} samples for agent {} from a second process (the first one to write them owns them): dropped",
                   topic, key);
    }
    rejected_ += n - seen;
    seen = n;
  }
}

void AgentLink::countIntruders() {
  countIntruders(*clock_, "swarm/clock");
  countIntruders(*ground_truth_, "swarm/ground_truth");
  countIntruders(*lidar_, "swarm/lidar");
}

bool AgentLink::convertGroundTruth(const GroundTruth& g, OwnState& out) {
  if (g.agent_id() != id_) return false;
  if (!std::isfinite(g.header().stamp()) || !finite(g.position()) || !finite(g.velocity()) ||
      !finite(g.acceleration()) || !finite(g.orientation()) || !finite(g.angular_velocity())) {
    reject("swarm/ground_truth with a non-finite field");
    return false;
  }
  const Eigen::Quaterniond q = toEigen(g.orientation());
  if (std::abs(q.norm() - 1.0) > 1e-3) {
    reject("swarm/ground_truth with a non-unit quaternion");
    return false;
  }
  if (g.state() > VEHICLE_LOST) {
    reject("swarm/ground_truth with an unknown vehicle state");
    return false;
  }
  for (double w : g.rotor_speed()) {
    if (!std::isfinite(w) || w < 0.0 || w > 1.5 * rotor_speed_max_) {
      reject("swarm/ground_truth with an impossible rotor speed");
      return false;
    }
  }
  if (!std::isfinite(g.command_stamp()) || g.command_stamp() > g.header().stamp()) {
    reject("swarm/ground_truth with a command stamp that is not finite or after the state's");
    return false;
  }
  out.stamp = g.header().stamp();
  out.position = toEigen(g.position());
  out.velocity = toEigen(g.velocity());
  out.acceleration = toEigen(g.acceleration());
  out.orientation = q.normalized();
  out.angular_velocity = toEigen(g.angular_velocity());
  for (std::size_t i = 0; i < 4; ++i) out.rotor_speed[i] = g.rotor_speed()[i];
  out.command_stamp = g.command_stamp();
  out.condition = static_cast<VehicleCondition>(g.state());
  return true;
}

bool AgentLink::convertScan(const LidarScan& s, LidarScanData& out) {
  const std::size_t rays = static_cast<std::size_t>(s.channels()) * s.azimuth_count();
  if (s.agent_id() != id_ || s.channels() == 0 || s.azimuth_count() == 0 || rays > kMaxRays ||
      s.ranges().size() != rays || s.points().size() > rays) {
    reject("swarm/lidar with inconsistent sizes");
    return false;
  }
  if (!std::isfinite(s.header().stamp()) || !finite(s.sensor_position()) || !finite(s.sensor_orientation()) ||
      !std::isfinite(s.elevation_min()) || !std::isfinite(s.elevation_max()) || !std::isfinite(s.azimuth_step()) ||
      !(s.range_max() > 0.0) || !std::isfinite(s.range_max()) || !(s.range_min() >= 0.0)) {
    reject("swarm/lidar with a non-finite or impossible geometry field");
    return false;
  }
  for (float r : s.ranges()) {
    if (!std::isfinite(r) || r < 0.0f || r > static_cast<float>(s.range_max()) * 1.01f + 1.0f) {
      reject("swarm/lidar with an impossible range");
      return false;
    }
  }
  out.agent_id = s.agent_id();
  out.seq = s.header().seq();
  out.stamp = s.header().stamp();
  out.sensor_position = toEigen(s.sensor_position());
  out.sensor_orientation = toEigen(s.sensor_orientation()).normalized();
  out.channels = static_cast<int>(s.channels());
  out.azimuth_count = static_cast<int>(s.azimuth_count());
  out.elevation_min = s.elevation_min();
  out.elevation_max = s.elevation_max();
  out.azimuth_step = s.azimuth_step();
  out.range_min = s.range_min();
  out.range_max = s.range_max();
  out.ranges = s.ranges();
  out.points.clear();
  out.points.reserve(s.points().size());
  for (const Point3f& p : s.points()) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
      reject("swarm/lidar with a non-finite point");
      return false;
    }
    out.points.emplace_back(p.x(), p.y(), p.z());
  }
  return true;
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
  for (const Pose& p : peer_poses_->take()) {
    PeerSamples* ps = sender(p.agent_id(), "swarm/pose");
    if (ps == nullptr || p.header().seq() <= ps->poses.received()) continue;
    std::optional<PoseSample> sample;
    if (!std::isfinite(p.header().stamp()) || !sanePoints({p.position()}) || !finite(p.velocity()) ||
        !std::isfinite(p.position_sigma()) || p.position_sigma() < 0.0) {
      reject("swarm/pose of agent " + std::to_string(p.agent_id()) + " with a non-finite field");
    } else {
      sample = PoseSample{p.header().stamp(), toEigen(p.position()), toEigen(p.velocity()), p.position_sigma()};
    }
    ps->poses.add(p.header().seq(), std::move(sample));
  }
  for (const Path& p : peer_paths_->take()) {
    PeerSamples* ps = sender(p.agent_id(), "swarm/path");
    if (ps == nullptr || p.version() <= ps->paths.received()) continue;
    const std::string who = "swarm/path of agent " + std::to_string(ps->id());
    std::optional<planning::SharedPath> sample;
    if (!std::isfinite(p.header().stamp()) || !(std::abs(p.altitude()) < kMaxCoordinate) || !sanePoints({p.goal()})) {
      reject(who + " with a non-finite or impossible field");
    } else if (p.waypoints().empty() || p.waypoints().size() > kMaxWaypoints) {
      reject(who + " with " + std::to_string(p.waypoints().size()) + " waypoints (1.." + std::to_string(kMaxWaypoints) +
             ")");
    } else if (!sanePoints(p.waypoints())) {
      reject(who + " with a non-finite or impossible waypoint");
    } else {
      planning::SharedPath path;
      path.version = p.version();
      path.priority = p.priority();
      path.altitude = p.altitude();
      path.waypoints = toEigen(p.waypoints());
      path.goal = dds::toEigen(p.goal());
      path.reaches_goal = p.reaches_goal();
      path.stamp = p.header().stamp();
      sample = std::move(path);
    }
    ps->paths.add(p.version(), std::move(sample));
  }
  for (const Trajectory& t : peer_trajectories_->take()) {
    PeerSamples* ps = sender(t.agent_id(), "swarm/trajectory");
    if (ps == nullptr || t.version() <= ps->trajectories.received()) continue;
    const std::string who = "swarm/trajectory of agent " + std::to_string(ps->id());
    const std::size_t n = t.control_points().size();
    std::optional<planning::SharedTrajectory> sample;
    if (!std::isfinite(t.header().stamp()) || !std::isfinite(t.start_time()) || !std::isfinite(t.knot_interval()) ||
        !(t.knot_interval() > 1e-3) || t.knot_interval() > 10.0) {
      reject(who + " with a non-finite or impossible time field");
    } else if (t.order() < 2 || t.order() > 10 || n < t.order() || n > kMaxControlPoints) {
      reject(who + " of order " + std::to_string(t.order()) + " with " + std::to_string(n) +
             " control points (order 2..10, order.." + std::to_string(kMaxControlPoints) + " points)");
    } else if (!sanePoints(t.control_points())) {
      reject(who + " with a non-finite or impossible control point");
    } else {
      planning::SharedTrajectory traj;
      traj.version = t.version();
      traj.path_version = t.path_version();
      traj.spline =
          UniformBSpline(toEigen(t.control_points()), static_cast<int>(t.order()), t.start_time(), t.knot_interval());
      traj.emergency = t.emergency();
      traj.stamp = t.header().stamp();
      sample = std::move(traj);
    }
    ps->trajectories.add(t.version(), std::move(sample));
  }
  for (const Priority& m : peer_priorities_->take()) {
    PeerSamples* ps = sender(m.agent_id(), "swarm/priority");
    if (ps == nullptr || m.version() <= ps->priorities.received()) continue;
    const bool targeted = m.kind() != PRIORITY_HEARTBEAT;
    std::optional<planning::PriorityMessage> sample;
    if (!std::isfinite(m.header().stamp()) || m.kind() > PRIORITY_YIELD) {
      reject("swarm/priority of agent " + std::to_string(m.agent_id()) + " with an impossible field");
    } else if (targeted && m.target_agent_id() != id_ && peer(m.target_agent_id()) == nullptr) {
      reject("swarm/priority of agent " + std::to_string(m.agent_id()) + " about agent " +
             std::to_string(m.target_agent_id()) + ", which is not in the scenario");
    } else {
      planning::PriorityMessage out;
      out.from = m.agent_id();
      out.version = m.version();
      out.level = m.level();
      out.kind = static_cast<planning::PriorityKind>(m.kind());
      out.target = m.target_agent_id();
      out.conflict_path_version = m.conflict_path_version();
      out.escalation = m.escalation();
      out.reason = m.reason();
      out.stamp = m.header().stamp();
      sample = std::move(out);
    }
    ps->priorities.add(m.version(), std::move(sample));
  }
}

TickStatus AgentLink::waitTick(std::chrono::milliseconds timeout, TickInput& out) {
  TickStatus result = TickStatus::kTimeout;
  std::string waiting_for;  // what the barrier lacks, for the log
  auto ready = [&]() {
    waiting_for.clear();
    for (const Clock& c : clock_->take()) {
      const bool sane = std::isfinite(c.header().stamp()) && c.header().stamp() >= 0.0 && std::isfinite(c.dt()) &&
                        c.dt() > 0.0 && c.dt() <= 1.0 && c.agents().size() <= kMaxAgentsInClock &&
                        c.phase() <= PHASE_ENDED && c.mode() <= CLOCK_MODE_REALTIME;
      if (!sane) {
        reject("swarm/clock with an impossible field");
        continue;
      }
      std::uint64_t scan_seq = 0;
      std::vector<PeerTick> peer_ticks;
      for (const AgentTick& a : c.agents()) {
        if (a.agent_id() == id_) {
          scan_seq = a.scan_seq();
        } else {
          peer_ticks.push_back(
              {a.agent_id(), {a.live(), a.pose_seq(), a.path_version(), a.trajectory_version(), a.priority_version()}});
        }
      }
      pending_.push_back({c.tick(), c.header().stamp(), c.dt(), c.mode() == CLOCK_MODE_LOCKSTEP,
                          static_cast<int>(c.phase()), scan_seq, std::move(peer_ticks)});
    }
    if (pending_.empty()) return false;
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
    // The barrier: the own ground truth of this tick, and the scan the world listed for it.
    const auto g = ground_truth_->latest(id_);
    if (!g) {
      waiting_for = "the own ground truth";
      return false;
    }
    OwnState own;
    if (g->header().seq() == bad_ground_truth_seq_) return false;  // rejected (and counted) already
    if (!convertGroundTruth(*g, own)) {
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
      for (const PeerTick& pt : p.peers) {
        const PeerSamples* ps = peer(pt.id);
        if (ps == nullptr || !pt.listed.live) continue;
        const std::string missing = ps->missing(pt.listed);
        if (!missing.empty()) {
          waiting_for = "agent " + std::to_string(pt.id) + ": " + missing;
          return false;
        }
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
      if (!s || s->header().seq() < p.scan_seq) {
        waiting_for = "the own scan " + std::to_string(p.scan_seq);
        return false;
      }
      if (running) {
        LidarScanData data;
        if (convertScan(*s, data)) scan = std::move(data);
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
    if (wakeup_.waitFor(ready, std::min<std::chrono::milliseconds>(kSlice, timeout - waited))) return result;
    if (!waiting_for.empty())
      spdlog::warn("tick {} waits for {}", pending_.empty() ? 0 : pending_.front().tick, waiting_for);
  }
  return TickStatus::kTimeout;
}

void AgentLink::answer(const TickInput& tick, const TickOutput& o) {
  // A pose is stamped with the time of the state it describes: in realtime the own ground truth can be newer
  // than the tick being answered (in lockstep the two are the same).
  publishPose(o.estimate.stamp, o.estimate, o.position_sigma);
  if (o.path) publishPath(tick.time, *o.path);
  for (const planning::PriorityMessage& m : o.messages) publishPriority(tick.time, m);
  if (o.trajectory) publishTrajectory(tick.time, *o.trajectory);
  if (o.status) publishStatus(tick.time, *o.status);
  sendCommand(tick, o.rotor_speed, o.armed);
}

void AgentLink::sendCommand(const TickInput& tick, const std::array<double, 4>& rotor_speed, bool armed) {
  ControlCommand c;
  c.agent_id(id_);
  c.header().stamp(tick.time);
  c.header().seq(++command_seq_);
  c.tick(tick.tick);
  std::array<double, 4> w;
  for (int i = 0; i < 4; ++i) {
    w[static_cast<std::size_t>(i)] = std::isfinite(rotor_speed[static_cast<std::size_t>(i)])
                                         ? std::clamp(rotor_speed[static_cast<std::size_t>(i)], 0.0, rotor_speed_max_)
                                         : 0.0;
  }
  c.rotor_speed(w);
  c.armed(armed);
  c.status_version(status_version_);
  c.path_version(path_version_);
  c.trajectory_version(trajectory_version_);
  c.priority_version(priority_version_);
  c.pose_seq(pose_seq_);
  control_->write(c);
}

void AgentLink::publishPose(double stamp, const OwnState& e, double position_sigma) {
  Pose p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  p.header().seq(++pose_seq_);
  p.position(toIdl(e.position));
  p.velocity(toIdl(e.velocity));
  p.orientation(toIdl(e.orientation));
  p.position_sigma(position_sigma);
  pose_->write(p);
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
  countIntruders();
  s.rejected_samples(static_cast<std::uint32_t>(rejected_));
  s.replans(static_cast<std::uint32_t>(r.replans));
  status_->write(s);
}

// A sample the middleware refused is not announced in the next command (peers would wait for it forever in
// lockstep): the topic's announced version goes back to the last one sent. Returns 0.
std::uint32_t AgentLink::unsent(const char* topic, std::uint32_t& announced, std::uint32_t previous) {
  spdlog::warn("{}: the middleware refused a sample; it is not announced", topic);
  announced = previous;
  return 0;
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
  if (!path_->write(p)) return unsent("swarm/path", path_version_, previous);
  return path_version_;
}

std::uint32_t AgentLink::publishPriority(double stamp, const planning::PriorityMessage& m) {
  Priority p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  p.header().seq(++priority_seq_);
  const std::uint32_t previous = priority_version_++;
  p.version(priority_version_);
  p.level(m.level);
  p.kind(static_cast<PriorityKind>(m.kind));
  p.target_agent_id(m.target);
  p.conflict_path_version(m.conflict_path_version);
  p.escalation(m.escalation);
  p.reason(m.reason.substr(0, 128));
  if (!priority_->write(p)) return unsent("swarm/priority", priority_version_, previous);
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
  if (!trajectory_->write(p)) return unsent("swarm/trajectory", trajectory_version_, previous);
  return trajectory_version_;
}

}  // namespace swarm::agent
