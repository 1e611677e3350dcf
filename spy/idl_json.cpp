#include "spy/idl_json.hpp"

namespace swarm::spy {
namespace {

using nlohmann::json;

json vec(const Vec3& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
json quat(const Quat& q) { return {{"w", q.w()}, {"x", q.x()}, {"y", q.y()}, {"z", q.z()}}; }
json header(const Header& h) { return {{"stamp", h.stamp()}, {"seq", h.seq()}}; }
json vecs(const std::vector<Vec3>& vs) {
  json out = json::array();
  for (const Vec3& v : vs) out.push_back(vec(v));
  return out;
}
json timing(const StageTiming& t) {
  return {{"count", t.count()},   {"median_ms", t.median_ms()}, {"p99_ms", t.p99_ms()},
          {"max_ms", t.max_ms()}, {"total_ms", t.total_ms()},   {"histogram", t.histogram()}};
}
// The first members of every topic type.
// A string off the wire as JSON text: bytes that are not UTF-8 become U+FFFD (an agent's detail can hold any
// bytes, and JSON output of them would throw).
json text(const std::string& s) {
  return json::parse(json(s).dump(-1, ' ', false, json::error_handler_t::replace));
}
json base(std::uint32_t agent_id, const Header& h) { return {{"agent_id", agent_id}, {"header", header(h)}}; }

const char* name(ClockMode m) { return m == CLOCK_MODE_LOCKSTEP ? "CLOCK_MODE_LOCKSTEP" : "CLOCK_MODE_REALTIME"; }
const char* name(MissionPhase p) {
  switch (p) {
    case PHASE_WAITING:
      return "PHASE_WAITING";
    case PHASE_RUNNING:
      return "PHASE_RUNNING";
    case PHASE_ENDED:
      return "PHASE_ENDED";
  }
  return "?";
}
const char* name(VehicleState s) {
  switch (s) {
    case VEHICLE_LANDED:
      return "VEHICLE_LANDED";
    case VEHICLE_FLYING:
      return "VEHICLE_FLYING";
    case VEHICLE_FAILSAFE:
      return "VEHICLE_FAILSAFE";
    case VEHICLE_CRASHED:
      return "VEHICLE_CRASHED";
    case VEHICLE_LOST:
      return "VEHICLE_LOST";
  }
  return "?";
}
const char* name(CollisionKind k) {
  switch (k) {
    case COLLISION_OBSTACLE:
      return "COLLISION_OBSTACLE";
    case COLLISION_GROUND:
      return "COLLISION_GROUND";
    case COLLISION_INTER_AGENT:
      return "COLLISION_INTER_AGENT";
  }
  return "?";
}
const char* name(CommandKind k) {
  switch (k) {
    case COMMAND_ROTOR_SPEEDS:
      return "COMMAND_ROTOR_SPEEDS";
    case COMMAND_SETPOINT:
      return "COMMAND_SETPOINT";
  }
  return "?";
}
const char* name(PriorityKind k) {
  switch (k) {
    case PRIORITY_HEARTBEAT:
      return "PRIORITY_HEARTBEAT";
    case PRIORITY_REPLAN_REQUEST:
      return "PRIORITY_REPLAN_REQUEST";
    case PRIORITY_REPLAN_DONE:
      return "PRIORITY_REPLAN_DONE";
    case PRIORITY_YIELD:
      return "PRIORITY_YIELD";
  }
  return "?";
}
const char* name(AgentState s) {
  switch (s) {
    case AGENT_STARTING:
      return "AGENT_STARTING";
    case AGENT_TAKING_OFF:
      return "AGENT_TAKING_OFF";
    case AGENT_FLYING:
      return "AGENT_FLYING";
    case AGENT_GOAL_REACHED:
      return "AGENT_GOAL_REACHED";
    case AGENT_LANDING:
      return "AGENT_LANDING";
    case AGENT_LANDED:
      return "AGENT_LANDED";
    case AGENT_EMERGENCY:
      return "AGENT_EMERGENCY";
    case AGENT_FAILED:
      return "AGENT_FAILED";
  }
  return "?";
}

}  // namespace

json toJson(const Clock& s) {
  json j = base(s.agent_id(), s.header());
  j["tick"] = s.tick();
  j["dt"] = s.dt();
  j["mode"] = name(s.mode());
  j["realtime_factor"] = s.realtime_factor();
  j["phase"] = name(s.phase());
  json agents = json::array();
  for (const AgentTick& a : s.agents()) {
    agents.push_back({{"agent_id", a.agent_id()},
                      {"live", a.live()},
                      {"scan_seq", a.scan_seq()},
                      {"path_version", a.path_version()},
                      {"trajectory_version", a.trajectory_version()},
                      {"priority_version", a.priority_version()},
                      {"status_version", a.status_version()},
                      {"pose_seq", a.pose_seq()}});
  }
  j["agents"] = agents;
  return j;
}

json toJson(const GroundTruth& s) {
  json j = base(s.agent_id(), s.header());
  j["position"] = vec(s.position());
  j["velocity"] = vec(s.velocity());
  j["acceleration"] = vec(s.acceleration());
  j["orientation"] = quat(s.orientation());
  j["angular_velocity"] = vec(s.angular_velocity());
  j["rotor_speed"] = s.rotor_speed();
  j["state"] = name(s.state());
  j["command_stamp"] = s.command_stamp();
  return j;
}

json toJson(const LidarScan& s) {
  json j = base(s.agent_id(), s.header());
  j["sensor_position"] = vec(s.sensor_position());
  j["sensor_orientation"] = quat(s.sensor_orientation());
  j["channels"] = s.channels();
  j["azimuth_count"] = s.azimuth_count();
  j["elevation_min"] = s.elevation_min();
  j["elevation_max"] = s.elevation_max();
  j["azimuth_step"] = s.azimuth_step();
  j["range_min"] = s.range_min();
  j["range_max"] = s.range_max();
  j["ranges"] = s.ranges();
  json points = json::array();
  for (const Point3f& p : s.points()) points.push_back({{"x", p.x()}, {"y", p.y()}, {"z", p.z()}});
  j["points"] = points;
  return j;
}

json toJson(const ControlCommand& s) {
  json j = base(s.agent_id(), s.header());
  j["tick"] = s.tick();
  j["rotor_speed"] = s.rotor_speed();
  j["armed"] = s.armed();
  j["path_version"] = s.path_version();
  j["trajectory_version"] = s.trajectory_version();
  j["priority_version"] = s.priority_version();
  j["status_version"] = s.status_version();
  j["pose_seq"] = s.pose_seq();
  j["kind"] = name(s.kind());
  const Setpoint& p = s.setpoint();
  j["setpoint"] = {{"time", p.time()},         {"position", vec(p.position())}, {"velocity", vec(p.velocity())},
                   {"acceleration", vec(p.acceleration())}, {"jerk", vec(p.jerk())}, {"yaw", p.yaw()},
                   {"yaw_rate", p.yaw_rate()}};
  return j;
}

json toJson(const CollisionEvent& s) {
  json j = base(s.agent_id(), s.header());
  j["kind"] = name(s.kind());
  j["other_agent_id"] = s.other_agent_id();
  j["obstacle_index"] = s.obstacle_index();
  j["position"] = vec(s.position());
  j["relative_speed"] = s.relative_speed();
  return j;
}

json toJson(const WorldDescription& s) {
  json j = base(s.agent_id(), s.header());
  j["scenario"] = text(s.scenario());
  j["bounds_min"] = vec(s.bounds_min());
  j["bounds_max"] = vec(s.bounds_max());
  j["d_uav"] = s.d_uav();
  j["flight_height"] = s.flight_height();
  j["goal_tolerance"] = s.goal_tolerance();
  j["vehicle_radius"] = s.vehicle_radius();
  j["obstacles"] = json::array();
  for (const ObstacleInfo& o : s.obstacles()) {
    j["obstacles"].push_back({{"shape", o.shape() == OBSTACLE_BOX ? "OBSTACLE_BOX" : "OBSTACLE_CYLINDER"},
                              {"center", vec(o.center())},
                              {"size", vec(o.size())},
                              {"radius", o.radius()},
                              {"height", o.height()}});
  }
  j["agents"] = json::array();
  for (const AgentInfo& a : s.agents()) {
    j["agents"].push_back(
        {{"agent_id", a.agent_id()}, {"priority", a.priority()}, {"start", vec(a.start())}, {"goal", vec(a.goal())}});
  }
  return j;
}

json toJson(const FleetTruth& s) {
  json j = base(s.agent_id(), s.header());
  j["tick"] = s.tick();
  j["vehicles"] = json::array();
  for (const GroundTruth& g : s.vehicles()) j["vehicles"].push_back(toJson(g));
  return j;
}

json toJson(const Pose& s) {
  json j = base(s.agent_id(), s.header());
  j["position"] = vec(s.position());
  j["velocity"] = vec(s.velocity());
  j["orientation"] = quat(s.orientation());
  j["position_sigma"] = s.position_sigma();
  return j;
}

json toJson(const Path& s) {
  json j = base(s.agent_id(), s.header());
  j["version"] = s.version();
  j["priority"] = s.priority();
  j["altitude"] = s.altitude();
  j["waypoints"] = vecs(s.waypoints());
  j["goal"] = vec(s.goal());
  j["reaches_goal"] = s.reaches_goal();
  return j;
}

json toJson(const Priority& s) {
  json j = base(s.agent_id(), s.header());
  j["version"] = s.version();
  j["level"] = s.level();
  j["kind"] = name(s.kind());
  j["target_agent_id"] = s.target_agent_id();
  j["conflict_path_version"] = s.conflict_path_version();
  j["escalation"] = s.escalation();
  j["reason"] = text(s.reason().c_str());
  return j;
}

json toJson(const Trajectory& s) {
  json j = base(s.agent_id(), s.header());
  j["version"] = s.version();
  j["path_version"] = s.path_version();
  j["order"] = s.order();
  j["start_time"] = s.start_time();
  j["knot_interval"] = s.knot_interval();
  j["control_points"] = vecs(s.control_points());
  j["emergency"] = s.emergency();
  return j;
}

json toJson(const Status& s) {
  json j = base(s.agent_id(), s.header());
  j["version"] = s.version();
  j["state"] = name(s.state());
  j["goal_reached"] = s.goal_reached();
  j["distance_to_goal"] = s.distance_to_goal();
  j["detail"] = text(s.detail().c_str());
  j["mapping"] = timing(s.mapping());
  j["frontend"] = timing(s.frontend());
  j["backend"] = timing(s.backend());
  j["control"] = timing(s.control());
  j["rejected_samples"] = s.rejected_samples();
  j["overflowed_samples"] = s.overflowed_samples();
  j["refused_writes"] = s.refused_writes();
  j["reconnects"] = s.reconnects();
  j["replans"] = s.replans();
  j["peers_down"] = s.peers_down();
  j["peers_off_trajectory"] = s.peers_off_trajectory();
  return j;
}

}  // namespace swarm::spy
