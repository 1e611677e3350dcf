#include "agent/node/agent_link.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "common/dds/convert.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"

namespace swarm::agent {
namespace {

using dds::finite;
using dds::toEigen;
using dds::toIdl;

constexpr std::size_t kMaxRays = 4'000'000;
constexpr std::size_t kMaxAgentsInClock = 4096;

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
                     const std::vector<std::uint32_t>& agent_ids)
    : id_(agent_id), rotor_speed_max_(rotor_speed_max), agent_ids_(agent_ids) {
  for (std::uint32_t id : agent_ids) {
    if (id == agent_id) continue;
    PeerState p;
    p.id = id;
    peers_.push_back(p);
  }
  participant_ = std::make_unique<dds::Participant>(options, "swarm-agent-" + std::to_string(agent_id));
  dds::ReaderOptions clock_options;
  clock_options.queue_capacity = 1024;
  clock_options.wakeup = &wakeup_;
  clock_ = std::make_unique<dds::Reader<Clock>>(*participant_, clock_options);
  dds::ReaderOptions own;
  own.only_key = agent_id;
  own.wakeup = &wakeup_;
  ground_truth_ = std::make_unique<dds::Reader<GroundTruth>>(*participant_, own);
  lidar_ = std::make_unique<dds::Reader<LidarScan>>(*participant_, own);
  dds::ReaderOptions peers;
  peers.queue_capacity = 4096;
  peers.wakeup = &wakeup_;
  peer_poses_ = std::make_unique<dds::Reader<Pose>>(*participant_, peers);
  control_ = std::make_unique<dds::Writer<ControlCommand>>(*participant_);
  pose_ = std::make_unique<dds::Writer<Pose>>(*participant_);
  status_ = std::make_unique<dds::Writer<Status>>(*participant_);
}

AgentLink::~AgentLink() = default;

void AgentLink::reject(const std::string& what) {
  ++rejected_;
  // The first few in full, then a reminder every thousand (a flood must not drown the log).
  if (rejected_ <= 10 || rejected_ % 1000 == 0) spdlog::warn("rejected sample #{}: {}", rejected_, what);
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
  out.stamp = g.header().stamp();
  out.position = toEigen(g.position());
  out.velocity = toEigen(g.velocity());
  out.acceleration = toEigen(g.acceleration());
  out.orientation = q.normalized();
  out.angular_velocity = toEigen(g.angular_velocity());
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

void AgentLink::takePeerPoses() {
  for (const Pose& p : peer_poses_->take()) {
    if (p.agent_id() == id_) continue;  // our own, echoed by the middleware
    auto it = std::find_if(peers_.begin(), peers_.end(), [&](const PeerState& s) { return s.id == p.agent_id(); });
    if (it == peers_.end()) {
      reject("swarm/pose from agent " + std::to_string(p.agent_id()) + ", which is not in the scenario");
      continue;
    }
    if (!std::isfinite(p.header().stamp()) || !finite(p.position()) || !finite(p.velocity()) ||
        !std::isfinite(p.position_sigma()) || p.position_sigma() < 0.0) {
      reject("swarm/pose of agent " + std::to_string(p.agent_id()) + " with a non-finite field");
      continue;
    }
    if (p.header().seq() <= it->seq) continue;  // not newer
    it->seq = p.header().seq();
    it->stamp = p.header().stamp();
    it->position = toEigen(p.position());
    it->velocity = toEigen(p.velocity());
    it->position_sigma = p.position_sigma();
  }
}

TickStatus AgentLink::waitTick(std::chrono::milliseconds timeout, TickInput& out) {
  TickStatus result = TickStatus::kTimeout;
  auto ready = [&]() {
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
          peer_ticks.push_back({a.agent_id(), a.live(), a.pose_seq()});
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
    if (!g) return false;
    OwnState own;
    if (g->header().seq() == bad_ground_truth_seq_) return false;  // rejected (and counted) already
    if (!convertGroundTruth(*g, own)) {
      bad_ground_truth_seq_ = g->header().seq();
      return false;
    }
    if (p.lockstep ? std::abs(own.stamp - p.stamp) > 1e-9 : own.stamp < p.stamp - 1e-9) return false;
    // Lockstep: every live peer's pose that the world listed for this tick.
    takePeerPoses();
    for (const PeerTick& pt : p.peers) {
      auto it = std::find_if(peers_.begin(), peers_.end(), [&](const PeerState& s) { return s.id == pt.id; });
      if (it == peers_.end()) continue;
      it->live = pt.live;
      if (p.lockstep && pt.live && it->seq < pt.pose_seq) return false;
    }
    std::optional<LidarScanData> scan;
    if (p.scan_seq > last_scan_seq_) {
      const auto s = lidar_->latest(id_);
      if (!s || s->header().seq() < p.scan_seq) return false;
      LidarScanData data;
      if (convertScan(*s, data)) scan = std::move(data);
      last_scan_seq_ = s->header().seq();
    }
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(pick) + 1);
    out.tick = p.tick;
    out.time = p.stamp;
    out.dt = p.dt;
    out.lockstep = p.lockstep;
    out.running = p.phase == PHASE_RUNNING;
    out.own = own;
    out.scan = std::move(scan);
    out.peers = peers_;
    if (p.phase == PHASE_RUNNING) {
      last_tick_ = p.tick;
      have_tick_ = true;
    }
    result = TickStatus::kTick;
    return true;
  };
  if (!wakeup_.waitFor(ready, timeout)) return TickStatus::kTimeout;
  return result;
}

void AgentLink::sendCommand(const TickInput& tick, const std::array<double, 4>& rotor_speed, bool armed) {
  ControlCommand c;
  c.agent_id(id_);
  c.header().stamp(tick.time);
  c.header().seq(++command_seq_);
  c.tick(tick.tick);
  std::array<double, 4> w;
  for (int i = 0; i < 4; ++i) {
    w[static_cast<std::size_t>(i)] =
        std::isfinite(rotor_speed[static_cast<std::size_t>(i)])
            ? std::clamp(rotor_speed[static_cast<std::size_t>(i)], 0.0, rotor_speed_max_)
            : 0.0;
  }
  c.rotor_speed(w);
  c.armed(armed);
  c.status_version(status_version_);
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
  s.rejected_samples(static_cast<std::uint32_t>(rejected_));
  s.replans(static_cast<std::uint32_t>(r.replans));
  status_->write(s);
}

}  // namespace swarm::agent
