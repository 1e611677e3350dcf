#include "agent/node/own_samples.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "agent/node/tick_barrier.hpp"
#include "common/dds/convert.hpp"

namespace swarm::agent {
namespace {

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

// Until the new process sends, it announces what the world listed (which peers hold).
void OwnSamples::continueAfter(const ListedVersions& own) {
  pose_seq_ = own.pose;
  path_version_ = static_cast<std::uint32_t>(own.path);
  trajectory_version_ = static_cast<std::uint32_t>(own.trajectory);
  priority_version_ = static_cast<std::uint32_t>(own.priority);
  pose_floor_ = own.pose + kRestartGap;
  priority_floor_ = priority_version_ + kRestartGap;
}

Pose OwnSamples::pose(double stamp, const OwnState& e, double position_sigma) {
  Pose p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  previous_pose_seq_ = std::exchange(pose_seq_, std::max(pose_seq_, pose_floor_) + 1);
  p.header().seq(pose_seq_);
  p.position(dds::toIdl(e.position));
  p.velocity(dds::toIdl(e.velocity));
  p.orientation(dds::toIdl(e.orientation));
  p.position_sigma(position_sigma);
  return p;
}

Status OwnSamples::status(double stamp, const StatusReport& r, const Counters& counters) {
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
  s.rejected_samples(static_cast<std::uint32_t>(counters.rejected));
  s.overflowed_samples(static_cast<std::uint32_t>(counters.overflowed));
  s.refused_writes(static_cast<std::uint32_t>(counters.refused));
  s.reconnects(static_cast<std::uint32_t>(counters.reconnects));
  s.replans(static_cast<std::uint32_t>(r.replans));
  s.peers_down(r.peers_down);
  s.peers_off_trajectory(r.peers_off_trajectory);
  return s;
}

Path OwnSamples::path(double stamp, const planning::SharedPath& path) {
  Path p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  p.header().seq(++path_seq_);
  if (path.version <= path_version_) throw std::logic_error("swarm/path versions must increase");
  previous_path_version_ = std::exchange(path_version_, path.version);
  p.version(path.version);
  p.priority(path.priority);
  p.altitude(path.altitude);
  p.waypoints(toIdl(path.waypoints));
  p.goal(dds::toIdl(path.goal));
  p.reaches_goal(path.reaches_goal);
  return p;
}

Priority OwnSamples::priority(double stamp, const planning::PriorityMessage& m) {
  Priority p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  p.header().seq(++priority_seq_);
  previous_priority_version_ = std::exchange(priority_version_, std::max(priority_version_, priority_floor_) + 1);
  p.version(priority_version_);
  p.level(m.level);
  p.kind(static_cast<PriorityKind>(m.kind));
  p.target_agent_id(m.target);
  p.conflict_path_version(m.conflict_path_version);
  p.escalation(m.escalation);
  p.reason(m.reason.substr(0, 128));
  return p;
}

Trajectory OwnSamples::trajectory(double stamp, const planning::SharedTrajectory& t) {
  Trajectory p;
  p.agent_id(id_);
  p.header().stamp(stamp);
  p.header().seq(++trajectory_seq_);
  if (t.version <= trajectory_version_) throw std::logic_error("swarm/trajectory versions must increase");
  previous_trajectory_version_ = std::exchange(trajectory_version_, t.version);
  p.version(t.version);
  p.path_version(t.path_version);
  p.order(static_cast<std::uint32_t>(t.spline.order()));
  p.start_time(t.spline.startTime());
  p.knot_interval(t.spline.knotInterval());
  p.control_points(toIdl(t.spline.controlPoints()));
  p.emergency(t.emergency);
  return p;
}

ControlCommand OwnSamples::command(const TickInput& tick, const std::array<double, 4>& rotor_speed, bool armed,
                                   const std::optional<control::Reference>& setpoint, bool& fault) {
  fault = false;
  ControlCommand c;
  c.agent_id(id_);
  c.header().stamp(tick.time);
  c.header().seq(++command_seq_);
  c.tick(tick.tick);
  std::array<double, 4> w;
  for (std::size_t i = 0; i < 4; ++i) {
    w[i] = std::isfinite(rotor_speed[i]) ? std::clamp(rotor_speed[i], 0.0, rotor_speed_max_) : rotor_speed[i];
    fault = fault || !std::isfinite(w[i]);
  }
  c.rotor_speed(w);
  c.armed(armed);
  if (setpoint) {
    const control::Reference& r = *setpoint;
    c.kind(COMMAND_SETPOINT);
    c.rotor_speed({0.0, 0.0, 0.0, 0.0});
    c.setpoint().time(tick.time);
    c.setpoint().position(dds::toIdl(r.position));
    c.setpoint().velocity(dds::toIdl(r.velocity));
    c.setpoint().acceleration(dds::toIdl(r.acceleration));
    c.setpoint().jerk(dds::toIdl(r.jerk));
    c.setpoint().yaw(r.yaw);
    c.setpoint().yaw_rate(r.yaw_rate);
    fault = fault || !(r.position.allFinite() && r.velocity.allFinite() && r.acceleration.allFinite() &&
                       r.jerk.allFinite() && std::isfinite(r.yaw) && std::isfinite(r.yaw_rate));
  }
  c.status_version(status_version_);
  c.path_version(path_version_);
  c.trajectory_version(trajectory_version_);
  c.priority_version(priority_version_);
  c.pose_seq(pose_seq_);
  return c;
}

}  // namespace swarm::agent
