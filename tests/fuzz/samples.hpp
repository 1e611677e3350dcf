#pragma once
// Well-formed IDL samples of every topic the swarm's processes read, consistent with a scenario (the seeds of
// the fuzz corpus and the starting points of the sample-check tests), and their CDR wire form.

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "common/dds/topics.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::test {

inline Vec3 vec3(double x, double y, double z) {
  Vec3 v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}

inline Quat identityQuat() {
  Quat q;
  q.w(1.0);
  return q;
}

inline Header header(double stamp, std::uint64_t seq) {
  Header h;
  h.stamp(stamp);
  h.seq(seq);
  return h;
}

inline Clock sampleClock(const Scenario& sc, std::uint64_t tick) {
  Clock c;
  c.header(header(tick * 0.01, tick + 1));
  c.tick(tick);
  c.dt(0.01);
  c.mode(CLOCK_MODE_LOCKSTEP);
  c.phase(PHASE_RUNNING);
  for (const AgentSpec& a : sc.agents) {
    AgentTick t;
    t.agent_id(a.id);
    t.live(true);
    t.scan_seq(tick / 10);
    t.path_version(1);
    t.trajectory_version(tick / 50);
    t.priority_version(1);
    t.status_version(tick / 50);
    t.pose_seq(tick);
    c.agents().push_back(t);
  }
  return c;
}

inline GroundTruth sampleGroundTruth(const Scenario& sc, std::uint32_t id, double stamp) {
  const AgentSpec& a = *sc.findAgent(id);
  GroundTruth g;
  g.agent_id(id);
  g.header(header(stamp, 1 + static_cast<std::uint64_t>(stamp * 100)));
  g.position(vec3(a.start.x(), a.start.y(), a.start.z()));
  g.velocity(vec3(0.5, -0.2, 0.0));
  g.orientation(identityQuat());
  const double hover = 0.6 * sc.vehicle.rotor_speed_max;
  g.rotor_speed({hover, hover, hover, hover});
  g.state(VEHICLE_FLYING);
  g.command_stamp(stamp - 0.01);
  return g;
}

// A scan in the scenario's lidar geometry: a wall 4 m ahead returns the rays in front, the rest see nothing.
inline LidarScan sampleScan(const Scenario& sc, std::uint32_t id, std::uint64_t seq) {
  const config::LidarParams& l = sc.world.lidar;
  const AgentSpec& a = *sc.findAgent(id);
  LidarScan s;
  s.agent_id(id);
  s.header(header(seq * 0.1, seq));
  s.sensor_position(vec3(a.start.x(), a.start.y(), a.start.z()));
  s.sensor_orientation(identityQuat());
  s.channels(static_cast<std::uint32_t>(l.channels));
  s.azimuth_count(static_cast<std::uint32_t>(l.azimuthCount()));
  s.elevation_min(l.elevation_min_deg * M_PI / 180.0);
  s.elevation_max(l.elevation_max_deg * M_PI / 180.0);
  s.azimuth_step(2.0 * M_PI / l.azimuthCount());
  s.range_min(l.range_min);
  s.range_max(l.range_max);
  for (std::uint32_t c = 0; c < s.channels(); ++c) {
    const double el = l.channels > 1 ? s.elevation_min() + c * (s.elevation_max() - s.elevation_min()) / (l.channels - 1)
                                     : s.elevation_min();
    for (std::uint32_t k = 0; k < s.azimuth_count(); ++k) {
      const double az = k * s.azimuth_step();
      const double dx = std::cos(el) * std::cos(az), dy = std::cos(el) * std::sin(az), dz = std::sin(el);
      if (dx < 0.5) {
        s.ranges().push_back(0.0f);
        continue;
      }
      const double r = 4.0 / dx;
      s.ranges().push_back(static_cast<float>(r));
      Point3f p;
      p.x(static_cast<float>(a.start.x() + r * dx));
      p.y(static_cast<float>(a.start.y() + r * dy));
      p.z(static_cast<float>(a.start.z() + r * dz));
      s.points().push_back(p);
    }
  }
  return s;
}

inline Pose samplePose(std::uint32_t id, std::uint64_t seq) {
  Pose p;
  p.agent_id(id);
  p.header(header(seq * 0.01, seq));
  p.position(vec3(3.0, 4.0, 1.5));
  p.velocity(vec3(1.0, 0.0, 0.0));
  p.orientation(identityQuat());
  p.position_sigma(0.05);
  return p;
}

inline Path samplePath(std::uint32_t id, std::uint32_t version) {
  Path p;
  p.agent_id(id);
  p.header(header(1.0, version));
  p.version(version);
  p.priority(static_cast<std::int32_t>(id));
  p.altitude(1.5);
  for (int i = 0; i < 5; ++i) p.waypoints().push_back(vec3(2.0 + 5.0 * i, 4.0 + (i % 2), 1.5));
  p.goal(vec3(22.0, 4.0, 1.5));
  p.reaches_goal(true);
  return p;
}

inline Priority samplePriority(std::uint32_t id, std::uint32_t target, std::uint32_t version) {
  Priority m;
  m.agent_id(id);
  m.header(header(2.0, version));
  m.version(version);
  m.level(static_cast<std::int32_t>(id));
  m.kind(PRIORITY_REPLAN_REQUEST);
  m.target_agent_id(target);
  m.conflict_path_version(3);
  m.escalation(1);
  m.reason("crossing within r_thr");
  return m;
}

inline Trajectory sampleTrajectory(std::uint32_t id, std::uint32_t version) {
  Trajectory t;
  t.agent_id(id);
  t.header(header(1.5, version));
  t.version(version);
  t.path_version(1);
  t.order(6);
  t.start_time(1.0);
  t.knot_interval(0.5);
  for (int i = 0; i < 12; ++i) t.control_points().push_back(vec3(2.0 + 0.5 * i, 4.0, 1.5));
  t.emergency(false);
  return t;
}

inline ControlCommand sampleCommand(const Scenario& sc, std::uint32_t id, std::uint64_t tick) {
  ControlCommand c;
  c.agent_id(id);
  c.header(header(tick * 0.01, tick + 1));
  c.tick(tick);
  const double w = 0.6 * sc.vehicle.rotor_speed_max;
  c.rotor_speed({w, w, w, w});
  c.armed(true);
  c.path_version(1);
  c.pose_seq(tick);
  return c;
}

// The same as a setpoint (COMMAND_SETPOINT) climbing at 0.5 m/s above the agent's start.
inline ControlCommand sampleSetpointCommand(const Scenario& sc, std::uint32_t id, std::uint64_t tick) {
  ControlCommand c = sampleCommand(sc, id, tick);
  c.rotor_speed({0.0, 0.0, 0.0, 0.0});
  c.kind(COMMAND_SETPOINT);
  const AgentSpec* a = sc.findAgent(id);
  c.setpoint().time(c.header().stamp());
  c.setpoint().position().x(a != nullptr ? a->start.x() : 0.0);
  c.setpoint().position().y(a != nullptr ? a->start.y() : 0.0);
  c.setpoint().position().z(1.0);
  c.setpoint().velocity().z(0.5);
  return c;
}

// The CDR bytes a writer puts on the wire for `sample` (encapsulation header included).
template <class T>
std::vector<unsigned char> serialize(const T& sample) {
  typename dds::TopicTraits<T>::PubSubType type;
  T copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  if (!type.serialize(&copy, &payload)) return {};
  return std::vector<unsigned char>(payload.data, payload.data + payload.length);
}

// What a reader makes of `size` bytes off the wire, through the type support the readers register; false when
// they do not decode.
template <class T>
bool deserialize(const unsigned char* data, std::size_t size, T& out) {
  dds::CheckedType<T> type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  return type.deserialize(&payload, &out);
}

}  // namespace swarm::test
