#include "view/channel_schemas.hpp"

#include <functional>
#include <map>
#include <stdexcept>

namespace swarm::view {
namespace {

using nlohmann::json;

// A closed object: every member listed is required, no other member allowed.
json obj(std::vector<std::pair<std::string, json>> members) {
  json properties = json::object();
  json required = json::array();
  for (auto& [name, schema] : members) {
    required.push_back(name);
    properties[name] = std::move(schema);
  }
  return {{"type", "object"}, {"properties", properties}, {"required", required}, {"additionalProperties", false}};
}
json num() { return {{"type", "number"}}; }
json integer(double min = 0) { return {{"type", "integer"}, {"minimum", min}}; }
json str() { return {{"type", "string"}}; }
json boolean() { return {{"type", "boolean"}}; }
json array(json items, std::size_t max_items = 0) {
  json a = {{"type", "array"}, {"items", std::move(items)}};
  if (max_items > 0) a["maxItems"] = max_items;
  return a;
}
json oneOfNames(std::vector<std::string> names) { return {{"type", "string"}, {"enum", names}}; }
json nullable(json schema) { return {{"anyOf", json::array({std::move(schema), {{"type", "null"}}})}}; }

// --- Foxglove's types ----------------------------------------------------------------------------------
json time() { return obj({{"sec", integer()}, {"nsec", integer()}}); }
json vector3() { return obj({{"x", num()}, {"y", num()}, {"z", num()}}); }
json quaternion() { return obj({{"x", num()}, {"y", num()}, {"z", num()}, {"w", num()}}); }
json fpose() { return obj({{"position", vector3()}, {"orientation", quaternion()}}); }
json fcolor() {
  const json unit = {{"type", "number"}, {"minimum", 0}, {"maximum", 1}};
  return obj({{"r", unit}, {"g", unit}, {"b", unit}, {"a", unit}});
}
json sceneEntity() {
  const json sphere_or_cube = obj({{"pose", fpose()}, {"size", vector3()}, {"color", fcolor()}});
  const json cylinder = obj({{"pose", fpose()},
                             {"size", vector3()},
                             {"bottom_scale", num()},
                             {"top_scale", num()},
                             {"color", fcolor()}});
  const json line = obj({{"type", {{"type", "integer"}, {"enum", {0, 1, 2}}}},
                         {"pose", fpose()},
                         {"thickness", num()},
                         {"scale_invariant", boolean()},
                         {"points", array(vector3())},
                         {"color", fcolor()},
                         {"colors", array(fcolor())},
                         {"indices", array(integer())}});
  const json text = obj({{"pose", fpose()},
                         {"billboard", boolean()},
                         {"font_size", num()},
                         {"scale_invariant", boolean()},
                         {"color", fcolor()},
                         {"text", str()}});
  const json unused = array(json::object(), 0);  // the bridge sends none: arrows, triangles, models
  return obj({{"timestamp", time()},
              {"frame_id", str()},
              {"id", str()},
              {"lifetime", time()},
              {"frame_locked", boolean()},
              {"metadata", array(obj({{"key", str()}, {"value", str()}}))},
              {"arrows", unused},
              {"cubes", array(sphere_or_cube)},
              {"spheres", array(sphere_or_cube)},
              {"cylinders", array(cylinder)},
              {"lines", array(line)},
              {"triangles", unused},
              {"texts", array(text)},
              {"models", unused}});
}
json sceneUpdate() {
  return obj({{"deletions", array(obj({{"timestamp", time()}, {"type", integer()}, {"id", str()}}))},
              {"entities", array(sceneEntity())}});
}
json frameTransforms() {
  return obj({{"transforms", array(obj({{"timestamp", time()},
                                        {"parent_frame_id", str()},
                                        {"child_frame_id", str()},
                                        {"translation", vector3()},
                                        {"rotation", quaternion()}}))}});
}
json pointCloud() {
  return obj({{"timestamp", time()},
              {"frame_id", str()},
              {"pose", fpose()},
              {"point_stride", integer(1)},
              {"fields", array(obj({{"name", str()}, {"offset", integer()}, {"type", integer()}}))},
              {"data", {{"type", "string"}, {"contentEncoding", "base64"}}}});
}
json logEntry() {
  return obj({{"timestamp", time()},
              {"level", {{"type", "integer"}, {"enum", {0, 1, 2, 3, 4, 5}}}},
              {"message", str()},
              {"name", str()},
              {"file", str()},
              {"line", integer()}});
}

// --- the bridge's own ----------------------------------------------------------------------------------
json viewSummary() {
  return obj({{"scenario", str()},
              {"sim_time", num()},
              {"realtime_factor", num()},
              {"phase", oneOfNames({"unknown", "waiting", "running", "ended"})},
              {"d_uav", num()},
              {"min_separation", nullable(num())},
              {"min_separation_pair", array(integer(), 2)},
              {"close_pairs", array(obj({{"a", integer()}, {"b", integer()}, {"distance", num()}}))},
              {"collisions", integer()},
              {"rejected_samples", integer()},
              {"agents", array(obj({{"id", integer()},
                                    {"state", str()},
                                    {"vehicle", str()},
                                    {"at_goal", boolean()},
                                    {"distance_to_goal", num()},
                                    {"detail", str()},
                                    {"position", vector3()},
                                    {"stamp", num()}}))}});
}
json viewClient() { return obj({{"dropped", integer()}, {"queued", integer()}, {"sent", integer()}}); }

// --- the swarm's topics, as spy/idl_json.cpp writes them -----------------------------------------------
json vec() { return obj({{"x", num()}, {"y", num()}, {"z", num()}}); }
json quat() { return obj({{"w", num()}, {"x", num()}, {"y", num()}, {"z", num()}}); }
json header() { return obj({{"stamp", num()}, {"seq", integer()}}); }
json timing() {
  return obj({{"count", integer()},
              {"median_ms", num()},
              {"p99_ms", num()},
              {"max_ms", num()},
              {"total_ms", num()},
              {"histogram", array(integer())}});
}
json sample(std::vector<std::pair<std::string, json>> members) {
  members.insert(members.begin(), {{"agent_id", integer()}, {"header", header()}});
  return obj(std::move(members));
}
json rotors() {
  json a = array(num());
  a["minItems"] = 4;
  a["maxItems"] = 4;
  return a;
}

json clockSample() {
  return sample({{"tick", integer()},
                 {"dt", num()},
                 {"mode", oneOfNames({"CLOCK_MODE_LOCKSTEP", "CLOCK_MODE_REALTIME"})},
                 {"realtime_factor", num()},
                 {"phase", oneOfNames({"PHASE_WAITING", "PHASE_RUNNING", "PHASE_ENDED"})},
                 {"agents", array(obj({{"agent_id", integer()},
                                       {"live", boolean()},
                                       {"scan_seq", integer()},
                                       {"path_version", integer()},
                                       {"trajectory_version", integer()},
                                       {"priority_version", integer()},
                                       {"status_version", integer()},
                                       {"pose_seq", integer()}}))}});
}
json groundTruthSample() {
  return sample({{"position", vec()},
                 {"velocity", vec()},
                 {"acceleration", vec()},
                 {"orientation", quat()},
                 {"angular_velocity", vec()},
                 {"rotor_speed", rotors()},
                 {"state", oneOfNames({"VEHICLE_LANDED", "VEHICLE_FLYING", "VEHICLE_FAILSAFE", "VEHICLE_CRASHED",
                                       "VEHICLE_LOST"})},
                 {"command_stamp", num()}});
}
json fleetSample() { return sample({{"tick", integer()}, {"vehicles", array(groundTruthSample())}}); }
json lidarSample() {
  return sample({{"sensor_position", vec()},
                 {"sensor_orientation", quat()},
                 {"channels", integer()},
                 {"azimuth_count", integer()},
                 {"elevation_min", num()},
                 {"elevation_max", num()},
                 {"azimuth_step", num()},
                 {"range_min", num()},
                 {"range_max", num()},
                 {"ranges", array(num())},
                 {"points", array(vec())}});
}
json controlSample() {
  return sample({{"tick", integer()},
                 {"rotor_speed", rotors()},
                 {"armed", boolean()},
                 {"path_version", integer()},
                 {"trajectory_version", integer()},
                 {"priority_version", integer()},
                 {"status_version", integer()},
                 {"pose_seq", integer()},
                 {"kind", oneOfNames({"COMMAND_ROTOR_SPEEDS", "COMMAND_SETPOINT"})},
                 {"setpoint", obj({{"time", num()},
                                   {"position", vec()},
                                   {"velocity", vec()},
                                   {"acceleration", vec()},
                                   {"jerk", vec()},
                                   {"yaw", num()},
                                   {"yaw_rate", num()}})}});
}
json collisionSample() {
  return sample({{"kind", oneOfNames({"COLLISION_OBSTACLE", "COLLISION_GROUND", "COLLISION_INTER_AGENT"})},
                 {"other_agent_id", integer()},
                 {"obstacle_index", integer()},
                 {"position", vec()},
                 {"relative_speed", num()}});
}
json poseSample() {
  return sample({{"position", vec()}, {"velocity", vec()}, {"orientation", quat()}, {"position_sigma", num()}});
}
json pathSample() {
  return sample({{"version", integer()},
                 {"priority", integer(-1e9)},
                 {"altitude", num()},
                 {"waypoints", array(vec())},
                 {"goal", vec()},
                 {"reaches_goal", boolean()}});
}
json prioritySample() {
  return sample({{"version", integer()},
                 {"level", integer(-1e9)},
                 {"kind", oneOfNames({"PRIORITY_HEARTBEAT", "PRIORITY_REPLAN_REQUEST", "PRIORITY_REPLAN_DONE",
                                      "PRIORITY_YIELD"})},
                 {"target_agent_id", integer()},
                 {"conflict_path_version", integer()},
                 {"escalation", integer()},
                 {"reason", str()}});
}
json trajectorySample() {
  return sample({{"version", integer()},
                 {"path_version", integer()},
                 {"order", integer()},
                 {"start_time", num()},
                 {"knot_interval", num()},
                 {"control_points", array(vec())},
                 {"emergency", boolean()}});
}
json statusSample() {
  return sample({{"version", integer()},
                 {"state", oneOfNames({"AGENT_STARTING", "AGENT_TAKING_OFF", "AGENT_FLYING", "AGENT_GOAL_REACHED",
                                       "AGENT_LANDING", "AGENT_LANDED", "AGENT_EMERGENCY", "AGENT_FAILED"})},
                 {"goal_reached", boolean()},
                 {"distance_to_goal", num()},
                 {"detail", str()},
                 {"mapping", timing()},
                 {"frontend", timing()},
                 {"backend", timing()},
                 {"control", timing()},
                 {"rejected_samples", integer()},
                 {"overflowed_samples", integer()},
                 {"refused_writes", integer()},
                 {"reconnects", integer()},
                 {"replans", integer()},
                 {"peers_down", array(integer(), 256)},
                 {"peers_off_trajectory", array(integer(), 256)}});
}
json worldSample() {
  return sample({{"scenario", str()},
                 {"bounds_min", vec()},
                 {"bounds_max", vec()},
                 {"d_uav", num()},
                 {"flight_height", num()},
                 {"goal_tolerance", num()},
                 {"vehicle_radius", num()},
                 {"obstacles", array(obj({{"shape", oneOfNames({"OBSTACLE_BOX", "OBSTACLE_CYLINDER"})},
                                          {"center", vec()},
                                          {"size", vec()},
                                          {"radius", num()},
                                          {"height", num()}}))},
                 {"agents", array(obj({{"agent_id", integer()},
                                       {"priority", integer(-1e9)},
                                       {"start", vec()},
                                       {"goal", vec()}}))}});
}

}  // namespace

json schemaOf(const std::string& name) {
  static const std::map<std::string, std::function<json()>> kSchemas = {
      {"foxglove.SceneUpdate", sceneUpdate},
      {"foxglove.FrameTransforms", frameTransforms},
      {"foxglove.PointCloud", pointCloud},
      {"foxglove.Log", logEntry},
      {"skyswarm.ViewSummary", viewSummary},
      {"skyswarm.ViewClient", viewClient},
      {"swarm::Clock", clockSample},
      {"swarm::GroundTruth", groundTruthSample},
      {"swarm::LidarScan", lidarSample},
      {"swarm::ControlCommand", controlSample},
      {"swarm::CollisionEvent", collisionSample},
      {"swarm::Pose", poseSample},
      {"swarm::Path", pathSample},
      {"swarm::Priority", prioritySample},
      {"swarm::Trajectory", trajectorySample},
      {"swarm::Status", statusSample},
      {"swarm::WorldDescription", worldSample},
      {"swarm::FleetTruth", fleetSample},
  };
  const auto it = kSchemas.find(name);
  if (it == kSchemas.end()) throw std::invalid_argument("no schema named '" + name + "'");
  json s = it->second();
  s["$schema"] = "http://json-schema.org/draft-07/schema#";
  s["title"] = name;
  return s;
}

}  // namespace swarm::view
