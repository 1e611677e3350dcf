#include "agent/node/sample_checks.hpp"

#include <algorithm>
#include <cmath>

#include "common/dds/convert.hpp"
#include "common/scenario/scenario.hpp"
#include "common/types/wire_limits.hpp"
#include "idl/agent.h"
#include "idl/world.h"

namespace swarm::agent {
namespace {

using dds::finite;
using dds::toEigen;

bool sanePoints(const std::vector<Vec3>& points) {
  return std::all_of(points.begin(), points.end(), [](const Vec3& p) {
    return finite(p) && std::abs(p.x()) < kMaxCoordinate && std::abs(p.y()) < kMaxCoordinate &&
           std::abs(p.z()) < kMaxCoordinate;
  });
}

std::vector<Eigen::Vector3d> toEigenPoints(const std::vector<Vec3>& points) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(points.size());
  for (const Vec3& p : points) out.push_back(toEigen(p));
  return out;
}

}  // namespace

SampleLimits limitsOf(const Scenario& scenario) {
  SampleLimits l;
  l.rotor_speed_max = scenario.vehicle.rotor_speed_max;
  l.lidar_channels = scenario.world.lidar.channels;
  l.lidar_azimuth_count = scenario.world.lidar.azimuthCount();
  l.max_agents = scenario.agents.size();
  return l;
}

std::string checkClock(const Clock& c, const SampleLimits& limits) {
  const bool sane = std::isfinite(c.header().stamp()) && c.header().stamp() >= 0.0 && std::isfinite(c.dt()) &&
                    c.dt() > 0.0 && c.dt() <= 1.0 && c.phase() <= PHASE_ENDED && c.mode() <= CLOCK_MODE_REALTIME;
  if (!sane) return "swarm/clock with an impossible field";
  if (c.agents().size() > limits.max_agents) {
    return "swarm/clock listing " + std::to_string(c.agents().size()) + " agents (the scenario has " +
           std::to_string(limits.max_agents) + ")";
  }
  return "";
}

std::string checkGroundTruth(const GroundTruth& g, const SampleLimits& limits, OwnState& out) {
  if (!std::isfinite(g.header().stamp()) || !finite(g.position()) || !finite(g.velocity()) ||
      !finite(g.acceleration()) || !finite(g.orientation()) || !finite(g.angular_velocity())) {
    return "swarm/ground_truth with a non-finite field";
  }
  const Eigen::Quaterniond q = toEigen(g.orientation());
  if (std::abs(q.norm() - 1.0) > 1e-3) return "swarm/ground_truth with a non-unit quaternion";
  const std::optional<VehicleMode> mode = dds::vehicleModeOf(g.state());
  if (!mode) return "swarm/ground_truth with an unknown vehicle state";
  for (double w : g.rotor_speed()) {
    if (!std::isfinite(w) || w < 0.0 || w > 1.5 * limits.rotor_speed_max) {
      return "swarm/ground_truth with an impossible rotor speed";
    }
  }
  if (!std::isfinite(g.command_stamp()) || g.command_stamp() > g.header().stamp()) {
    return "swarm/ground_truth with a command stamp that is not finite or after the state's";
  }
  out.stamp = g.header().stamp();
  out.position = toEigen(g.position());
  out.velocity = toEigen(g.velocity());
  out.acceleration = toEigen(g.acceleration());
  out.orientation = q.normalized();
  out.angular_velocity = toEigen(g.angular_velocity());
  for (std::size_t i = 0; i < 4; ++i) out.rotor_speed[i] = g.rotor_speed()[i];
  out.command_stamp = g.command_stamp();
  out.condition = *mode;
  return "";
}

std::string checkScan(const LidarScan& s, const SampleLimits& limits, LidarScanData& out) {
  if (s.channels() != static_cast<std::uint32_t>(limits.lidar_channels) ||
      s.azimuth_count() != static_cast<std::uint32_t>(limits.lidar_azimuth_count)) {
    return "swarm/lidar with " + std::to_string(s.channels()) + " x " + std::to_string(s.azimuth_count()) +
           " rays (the scenario's lidar casts " + std::to_string(limits.lidar_channels) + " x " +
           std::to_string(limits.lidar_azimuth_count) + ")";
  }
  const std::size_t rays = static_cast<std::size_t>(s.channels()) * s.azimuth_count();
  if (s.ranges().size() != rays) return "swarm/lidar with inconsistent sizes";
  if (!std::isfinite(s.header().stamp()) || !sanePoints({s.sensor_position()}) || !finite(s.sensor_orientation()) ||
      !std::isfinite(s.elevation_min()) || !std::isfinite(s.elevation_max()) || !std::isfinite(s.azimuth_step()) ||
      !(s.range_max() > 0.0) || !std::isfinite(s.range_max()) || !(s.range_min() >= 0.0)) {
    return "swarm/lidar with a non-finite or impossible geometry field";
  }
  const Eigen::Quaterniond q = toEigen(s.sensor_orientation());
  if (std::abs(q.norm() - 1.0) > 1e-3) return "swarm/lidar with a non-unit sensor orientation";
  std::size_t returns = 0;
  for (float r : s.ranges()) {
    if (!std::isfinite(r) || r < 0.0f || r > static_cast<float>(s.range_max()) * 1.01f + 1.0f) {
      return "swarm/lidar with an impossible range";
    }
    if (r > 0.0f) ++returns;
  }
  // One point per return, in ray order, at its range from the sensor: a point missing would let the ray's
  // return be taken for free space, and a point elsewhere would put an obstacle where none was seen.
  if (s.points().size() != returns) {
    return "swarm/lidar with " + std::to_string(s.points().size()) + " points for " + std::to_string(returns) +
           " returns";
  }
  const Eigen::Vector3d origin = toEigen(s.sensor_position());
  const double tolerance = 1e-3 * (origin.norm() + s.range_max()) + 1e-3;  // float coordinates
  out.points.clear();
  out.points.reserve(returns);
  std::size_t next = 0;
  for (float r : s.ranges()) {
    if (r <= 0.0f) continue;
    const Point3f& p = s.points()[next++];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
      return "swarm/lidar with a non-finite point";
    }
    const Eigen::Vector3f point(p.x(), p.y(), p.z());
    if (std::abs((point.cast<double>() - origin).norm() - r) > tolerance) {
      return "swarm/lidar with a point that is not at its ray's range";
    }
    out.points.push_back(point);
  }
  out.agent_id = s.agent_id();
  out.seq = s.header().seq();
  out.stamp = s.header().stamp();
  out.sensor_position = origin;
  out.sensor_orientation = q.normalized();
  out.channels = static_cast<int>(s.channels());
  out.azimuth_count = static_cast<int>(s.azimuth_count());
  out.elevation_min = s.elevation_min();
  out.elevation_max = s.elevation_max();
  out.azimuth_step = s.azimuth_step();
  out.range_min = s.range_min();
  out.range_max = s.range_max();
  out.ranges = s.ranges();
  return "";
}

std::string checkPose(const Pose& p, PoseSample& out) {
  if (!std::isfinite(p.header().stamp()) || !sanePoints({p.position()}) || !finite(p.velocity()) ||
      !std::isfinite(p.position_sigma()) || p.position_sigma() < 0.0) {
    return "swarm/pose of agent " + std::to_string(p.agent_id()) + " with a non-finite field";
  }
  out = PoseSample{p.header().stamp(), toEigen(p.position()), toEigen(p.velocity()), p.position_sigma()};
  return "";
}

std::string checkPath(const Path& p, planning::SharedPath& out) {
  const std::string who = "swarm/path of agent " + std::to_string(p.agent_id());
  if (!std::isfinite(p.header().stamp()) || !(std::abs(p.altitude()) < kMaxCoordinate) || !sanePoints({p.goal()})) {
    return who + " with a non-finite or impossible field";
  }
  if (p.waypoints().empty() || p.waypoints().size() > wire::kMaxWaypoints) {
    return who + " with " + std::to_string(p.waypoints().size()) + " waypoints (1.." + std::to_string(wire::kMaxWaypoints) +
           ")";
  }
  if (!sanePoints(p.waypoints())) return who + " with a non-finite or impossible waypoint";
  out.version = p.version();
  out.priority = p.priority();
  out.altitude = p.altitude();
  out.waypoints = toEigenPoints(p.waypoints());
  out.goal = toEigen(p.goal());
  out.reaches_goal = p.reaches_goal();
  out.stamp = p.header().stamp();
  return "";
}

std::string checkTrajectory(const Trajectory& t, planning::SharedTrajectory& out) {
  const std::string who = "swarm/trajectory of agent " + std::to_string(t.agent_id());
  const std::size_t n = t.control_points().size();
  if (!std::isfinite(t.header().stamp()) || !std::isfinite(t.start_time()) || !(std::abs(t.start_time()) < 1e9) ||
      !std::isfinite(t.knot_interval()) || !(t.knot_interval() > 1e-3) || t.knot_interval() > 10.0) {
    return who + " with a non-finite or impossible time field";
  }
  if (t.order() < 2 || t.order() > 10 || n < t.order() || n > wire::kMaxControlPoints) {
    return who + " of order " + std::to_string(t.order()) + " with " + std::to_string(n) +
           " control points (order 2..10, order.." + std::to_string(wire::kMaxControlPoints) + " points)";
  }
  if (!sanePoints(t.control_points())) return who + " with a non-finite or impossible control point";
  out.version = t.version();
  out.path_version = t.path_version();
  out.spline =
      UniformBSpline(toEigenPoints(t.control_points()), static_cast<int>(t.order()), t.start_time(), t.knot_interval());
  out.emergency = t.emergency();
  out.stamp = t.header().stamp();
  return "";
}

std::string checkPriority(const Priority& m, const std::function<bool(std::uint32_t)>& known,
                          planning::PriorityMessage& out) {
  const std::string who = "swarm/priority of agent " + std::to_string(m.agent_id());
  if (!std::isfinite(m.header().stamp()) || m.kind() > PRIORITY_YIELD) return who + " with an impossible field";
  if (m.kind() != PRIORITY_HEARTBEAT && !known(m.target_agent_id())) {
    return who + " about agent " + std::to_string(m.target_agent_id()) + ", which is not in the scenario";
  }
  out.from = m.agent_id();
  out.version = m.version();
  out.level = m.level();
  out.kind = static_cast<planning::PriorityKind>(m.kind());
  out.target = m.target_agent_id();
  out.conflict_path_version = m.conflict_path_version();
  out.escalation = m.escalation();
  out.reason = m.reason();
  out.stamp = m.header().stamp();
  return "";
}

}  // namespace swarm::agent
