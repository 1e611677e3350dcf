#include "simulator/core/world_samples.hpp"

#include "common/dds/convert.hpp"

namespace swarm::sim {
namespace {

using dds::toIdl;

void convert(const LidarScanData& data, LidarScan& s) {
  s.agent_id(data.agent_id);
  s.header().stamp(data.stamp);
  s.header().seq(data.seq);
  s.sensor_position(toIdl(data.sensor_position));
  s.sensor_orientation(toIdl(data.sensor_orientation));
  s.channels(static_cast<std::uint32_t>(data.channels));
  s.azimuth_count(static_cast<std::uint32_t>(data.azimuth_count));
  s.elevation_min(data.elevation_min);
  s.elevation_max(data.elevation_max);
  s.azimuth_step(data.azimuth_step);
  s.range_min(data.range_min);
  s.range_max(data.range_max);
  s.ranges() = data.ranges;
  s.points().resize(data.points.size());
  for (std::size_t k = 0; k < data.points.size(); ++k) {
    s.points()[k].x(data.points[k].x());
    s.points()[k].y(data.points[k].y());
    s.points()[k].z(data.points[k].z());
  }
}

}  // namespace

const TickSamples& WorldSamples::tick(WorldCore& core, MissionPhase phase) {
  const double t = core.time();
  const std::size_t n = core.vehicleCount();
  out_.ground_truth.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const VehicleState s = core.state(i);
    GroundTruth& g = out_.ground_truth[i];
    g.agent_id(s.id);
    g.header().stamp(t);
    g.header().seq(++ground_truth_seq_);
    g.position(toIdl(s.position));
    g.velocity(toIdl(s.velocity));
    g.acceleration(toIdl(s.acceleration));
    g.orientation(toIdl(s.orientation));
    g.angular_velocity(toIdl(s.angular_velocity));
    g.rotor_speed(s.rotor_speed);
    g.state(toIdl(s.mode));
    g.command_stamp(core.appliedStamp(i));
  }
  // Scans go out once when cast; while waiting for agents they are repeated for late joiners.
  scans_.resize(n);
  out_.scans.clear();
  const std::vector<std::size_t> fresh = core.takeFreshScans();
  for (std::size_t i : fresh) convert(core.lastScan(i), scans_[i]);
  if (phase == PHASE_WAITING) {
    for (const LidarScan& s : scans_) {
      if (s.header().seq() > 0) out_.scans.push_back(&s);
    }
  } else if (phase == PHASE_RUNNING) {
    for (std::size_t i : fresh) out_.scans.push_back(&scans_[i]);
  }
  Clock& c = out_.clock;
  c.agent_id(0);
  c.header().stamp(t);
  c.header().seq(++clock_seq_);
  c.tick(core.tick());
  c.dt(core.dt());
  c.mode(lockstep_ ? CLOCK_MODE_LOCKSTEP : CLOCK_MODE_REALTIME);
  c.realtime_factor(lockstep_ ? 0.0 : realtime_factor_);
  c.phase(phase);
  c.agents().clear();
  for (const AgentListing& l : core.listing()) {
    AgentTick a;
    a.agent_id(l.id);
    a.live(l.live);
    a.scan_seq(l.scan_seq);
    a.path_version(l.path_version);
    a.trajectory_version(l.trajectory_version);
    a.priority_version(l.priority_version);
    a.status_version(l.status_version);
    a.pose_seq(l.pose_seq);
    c.agents().push_back(a);
  }
  return out_;
}

CollisionEvent WorldSamples::collision(const ContactEpisode& e, double t) {
  CollisionEvent ev;
  ev.agent_id(e.vehicle);
  ev.header().stamp(t);
  ev.header().seq(++collision_seq_);
  ev.kind(e.kind == ContactEpisode::Kind::kVehicle
              ? COLLISION_INTER_AGENT
              : (e.kind == ContactEpisode::Kind::kGround ? COLLISION_GROUND : COLLISION_OBSTACLE));
  ev.other_agent_id(e.other_vehicle);
  ev.obstacle_index(static_cast<std::uint32_t>(e.obstacle_index));
  ev.position(toIdl(e.position));
  ev.relative_speed(e.relative_speed);
  return ev;
}

}  // namespace swarm::sim
