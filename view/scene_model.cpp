#include "view/scene_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/dds/convert.hpp"
#include "common/math/bspline.hpp"

namespace swarm::view {
namespace {

using nlohmann::json;

constexpr std::size_t kMaxCollisionsDrawn = 256;

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
bool finite(const Quat& q) {
  return std::isfinite(q.w()) && std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z());
}
Eigen::Vector3d eig(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

json point(const Eigen::Vector3d& p) { return {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}}; }
json pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return {{"position", point(p)}, {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}
json color(double r, double g, double b, double a = 1.0) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }
json size(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }

// Each agent's colour, by its index in the scenario (a qualitative palette, repeated past ten).
json agentColor(std::size_t index, double alpha = 1.0) {
  static const double kPalette[10][3] = {{0.12, 0.47, 0.71}, {1.00, 0.50, 0.05}, {0.17, 0.63, 0.17},
                                         {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76},
                                         {0.50, 0.50, 0.50}, {0.74, 0.74, 0.13}, {0.09, 0.75, 0.81},
                                         {0.35, 0.35, 0.85}};
  const double* c = kPalette[index % 10];
  return color(c[0], c[1], c[2], alpha);
}
const json kRed = color(0.9, 0.1, 0.1);

json line(int type, const std::vector<Eigen::Vector3d>& points, const json& c, double thickness) {
  json pts = json::array();
  for (const auto& p : points) pts.push_back(point(p));
  return {{"type", type},          {"pose", pose(Eigen::Vector3d::Zero())},
          {"thickness", thickness}, {"scale_invariant", false},
          {"points", pts},         {"color", c},
          {"colors", json::array()}, {"indices", json::array()}};
}
constexpr int kLineStrip = 0;
constexpr int kLineList = 2;

json text(const Eigen::Vector3d& at, const std::string& s, double font_size) {
  return {{"pose", pose(at)},           {"billboard", true},     {"font_size", font_size},
          {"scale_invariant", false},   {"color", color(1, 1, 1)}, {"text", s}};
}

// A SceneEntity with every member Foxglove's schema has (the 3-D panel reads them all).
json entity(const std::string& id, double t) {
  return {{"timestamp", foxgloveTime(t)}, {"frame_id", "world"},       {"id", id},
          {"lifetime", foxgloveTime(0)},  {"frame_locked", false},     {"metadata", json::array()},
          {"arrows", json::array()},      {"cubes", json::array()},    {"spheres", json::array()},
          {"cylinders", json::array()},   {"lines", json::array()},    {"triangles", json::array()},
          {"texts", json::array()},       {"models", json::array()}};
}
json sceneUpdate(json entities) { return {{"deletions", json::array()}, {"entities", std::move(entities)}}; }

const char* vehicleStateName(VehicleState s) {
  switch (s) {
    case VEHICLE_LANDED:
      return "landed";
    case VEHICLE_FLYING:
      return "flying";
    case VEHICLE_FAILSAFE:
      return "failsafe";
    case VEHICLE_CRASHED:
      return "crashed";
    case VEHICLE_LOST:
      return "lost";
  }
  return "unknown";
}

// The state's name, "unknown" for a value the IDL does not name.
const char* stateName(AgentState s) {
  const char* name = dds::agentStateName(s);
  return name != nullptr ? name : "unknown";
}

std::string base64(const std::uint8_t* data, std::size_t n) {
  static const char kChars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t v = (std::uint32_t{data[i]} << 16) | (i + 1 < n ? std::uint32_t{data[i + 1]} << 8 : 0) |
                            (i + 2 < n ? std::uint32_t{data[i + 2]} : 0);
    out += kChars[(v >> 18) & 63];
    out += kChars[(v >> 12) & 63];
    out += i + 1 < n ? kChars[(v >> 6) & 63] : '=';
    out += i + 2 < n ? kChars[v & 63] : '=';
  }
  return out;
}

// The twelve edges of the box [lo, hi], as a line list.
std::vector<Eigen::Vector3d> boxEdges(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::vector<Eigen::Vector3d> out;
  const auto corner = [&](int i) {
    return Eigen::Vector3d((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  };
  for (int i = 0; i < 8; ++i) {
    for (int bit = 1; bit < 8; bit <<= 1) {
      if ((i & bit) == 0) {
        out.push_back(corner(i));
        out.push_back(corner(i | bit));
      }
    }
  }
  return out;
}

}  // namespace

json foxgloveTime(double seconds) {
  const std::uint64_t ns = nanoseconds(seconds);
  return {{"sec", ns / 1'000'000'000ULL}, {"nsec", ns % 1'000'000'000ULL}};
}

std::uint64_t nanoseconds(double seconds) {
  if (!std::isfinite(seconds) || seconds <= 0) return 0;
  return static_cast<std::uint64_t>(std::llround(seconds * 1e9));
}

bool SceneModel::reject() {
  ++rejected_;
  return false;
}

SceneModel::Vehicle* SceneModel::find(std::uint32_t id) {
  for (Vehicle& v : vehicles_) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

std::vector<std::uint32_t> SceneModel::agentIds() const {
  std::vector<std::uint32_t> out;
  for (const Vehicle& v : vehicles_) out.push_back(v.id);
  return out;
}

void SceneModel::log(int level, const std::string& name, const std::string& message) {
  logs_.push_back({{"timestamp", foxgloveTime(sim_time_)},
                   {"level", level},
                   {"message", message},
                   {"name", name},
                   {"file", ""},
                   {"line", 0}});
}

std::vector<json> SceneModel::takeLogs() {
  std::vector<json> out;
  out.swap(logs_);
  return out;
}

bool SceneModel::world(const WorldDescription& w) {
  if (!finite(w.bounds_min()) || !finite(w.bounds_max()) || !std::isfinite(w.d_uav()) || w.d_uav() <= 0 ||
      !std::isfinite(w.flight_height()) || !std::isfinite(w.goal_tolerance()) || !std::isfinite(w.vehicle_radius()) ||
      w.agents().empty() || w.agents().size() > MAX_AGENTS || w.obstacles().size() > MAX_OBSTACLES) {
    return reject();
  }
  for (const ObstacleInfo& o : w.obstacles()) {
    if (!finite(o.center()) || !finite(o.size()) || !std::isfinite(o.radius()) || !std::isfinite(o.height())) {
      return reject();
    }
  }
  for (const AgentInfo& a : w.agents()) {
    if (a.agent_id() == 0 || !finite(a.start()) || !finite(a.goal())) return reject();
  }
  const bool same_agents = world_ && world_->agents().size() == w.agents().size() &&
                           std::equal(w.agents().begin(), w.agents().end(), world_->agents().begin(),
                                      [](const AgentInfo& x, const AgentInfo& y) { return x.agent_id() == y.agent_id(); });
  world_ = w;
  if (!same_agents) {  // a new mission on the domain: start afresh
    vehicles_.clear();
    for (const AgentInfo& a : w.agents()) {
      Vehicle v;
      v.id = a.agent_id();
      v.goal = eig(a.goal());
      v.position = eig(a.start());
      vehicles_.push_back(v);
    }
    collisions_.clear();
    min_separation_ = -1.0;
    log(2, "swarm-view", "world of scenario '" + w.scenario() + "': " + std::to_string(w.agents().size()) +
                             " agents, " + std::to_string(w.obstacles().size()) + " obstacles");
  }
  return true;
}

bool SceneModel::groundTruth(const GroundTruth& g) {
  if (!takeGroundTruth(g)) return false;
  updateSeparation();
  return true;
}

std::vector<std::uint32_t> SceneModel::fleet(const FleetTruth& f) {
  std::vector<std::uint32_t> took;
  for (const GroundTruth& g : f.vehicles()) {
    if (takeGroundTruth(g)) took.push_back(g.agent_id());
  }
  if (!took.empty()) updateSeparation();  // once for the whole tick
  return took;
}

bool SceneModel::takeGroundTruth(const GroundTruth& g) {
  Vehicle* v = find(g.agent_id());
  if (v == nullptr || !finite(g.position()) || !finite(g.orientation()) || !std::isfinite(g.header().stamp())) {
    return reject();
  }
  if (v->seen && g.header().stamp() < v->stamp) return true;  // an older sample, arrived late: nothing new
  const Eigen::Vector3d p = eig(g.position());
  if (v->seen && g.state() != v->state) {
    log(g.state() == VEHICLE_CRASHED || g.state() == VEHICLE_LOST ? 4 : g.state() == VEHICLE_FAILSAFE ? 3 : 2,
        "agent " + std::to_string(v->id),
        "vehicle " + std::to_string(v->id) + ": " + vehicleStateName(v->state) + " -> " + vehicleStateName(g.state()));
  }
  v->seen = true;
  v->stamp = g.header().stamp();
  v->position = p;
  Eigen::Quaterniond q(g.orientation().w(), g.orientation().x(), g.orientation().y(), g.orientation().z());
  v->orientation = q.norm() > 1e-9 ? q.normalized() : Eigen::Quaterniond::Identity();
  v->state = g.state();
  if (v->trail.empty() || (v->trail.back() - p).norm() >= limits_.trail_spacing) {
    v->trail.push_back(p);
    while (v->trail.size() > limits_.trail_points) v->trail.pop_front();
  }
  sim_time_ = std::max(sim_time_, v->stamp);
  return true;
}

bool SceneModel::path(const Path& p) {
  Vehicle* v = find(p.agent_id());
  if (v == nullptr || p.waypoints().size() > MAX_WAYPOINTS) return reject();
  std::vector<Eigen::Vector3d> points;
  for (const Vec3& w : p.waypoints()) {
    if (!finite(w)) return reject();
    points.push_back(eig(w));
  }
  v->path = std::move(points);
  return true;
}

bool SceneModel::trajectory(const Trajectory& t) {
  Vehicle* v = find(t.agent_id());
  const std::size_t n = t.control_points().size();
  if (v == nullptr || n > MAX_CONTROL_POINTS || t.order() < 2 || t.order() > 10 || n < t.order() ||
      !std::isfinite(t.start_time()) || !std::isfinite(t.knot_interval()) || t.knot_interval() <= 0) {
    return reject();
  }
  std::vector<Eigen::Vector3d> cps;
  for (const Vec3& c : t.control_points()) {
    if (!finite(c)) return reject();
    cps.push_back(eig(c));
  }
  const UniformBSpline spline(cps, static_cast<int>(t.order()), t.start_time(), t.knot_interval());
  if (!std::isfinite(spline.endTime()) || spline.endTime() - spline.startTime() > 3600.0) return reject();
  std::vector<Eigen::Vector3d> points;
  for (double s = spline.startTime(); s < spline.endTime(); s += limits_.trajectory_step) {
    points.push_back(spline.evaluate(s));
  }
  points.push_back(spline.evaluate(spline.endTime()));
  v->trajectory = std::move(points);
  return true;
}

bool SceneModel::status(const Status& s) {
  Vehicle* v = find(s.agent_id());
  if (v == nullptr || static_cast<int>(s.state()) < 0 || static_cast<int>(s.state()) > static_cast<int>(AGENT_FAILED)) {
    return reject();
  }
  const std::string detail = s.detail().c_str();
  if (v->agent_state != s.state()) {
    log(s.state() == AGENT_FAILED      ? 4
        : s.state() == AGENT_EMERGENCY ? 3
                                       : 2,
        "agent " + std::to_string(v->id),
        "agent " + std::to_string(v->id) + ": " + stateName(s.state()) + (detail.empty() ? "" : " (" + detail + ")"));
  }
  v->agent_state = s.state();
  v->at_goal = s.goal_reached();
  v->distance_to_goal = std::isfinite(s.distance_to_goal()) ? s.distance_to_goal() : 0.0;
  v->detail = detail;
  return true;
}

bool SceneModel::clock(const Clock& c, double wall_s) {
  if (!std::isfinite(c.header().stamp()) || !std::isfinite(wall_s) || c.agents().size() > MAX_AGENTS) return reject();
  if (phase_ != c.phase()) {
    static const char* kPhases[] = {"waiting for the agents", "running", "ended"};
    const int index = std::clamp(static_cast<int>(c.phase()), 0, 2);
    log(2, "swarm-world", std::string("mission ") + kPhases[index]);
    phase_ = c.phase();
  }
  sim_time_ = std::max(sim_time_, c.header().stamp());
  // The real-time factor: sim time over wall time in the last two seconds of clocks.
  clock_history_.emplace_back(wall_s, c.header().stamp());
  while (clock_history_.size() > 2 && clock_history_.back().first - clock_history_.front().first > 2.0) {
    clock_history_.pop_front();
  }
  const double wall = clock_history_.back().first - clock_history_.front().first;
  if (wall > 0.2) realtime_factor_ = (clock_history_.back().second - clock_history_.front().second) / wall;
  return true;
}

bool SceneModel::collision(const CollisionEvent& c) {
  if (find(c.agent_id()) == nullptr || !finite(c.position()) || !std::isfinite(c.relative_speed())) return reject();
  if (collisions_.size() < kMaxCollisionsDrawn) collisions_.push_back(c);
  std::string what = c.kind() == COLLISION_OBSTACLE ? "an obstacle"
                     : c.kind() == COLLISION_GROUND ? "the ground"
                                                    : "vehicle " + std::to_string(c.other_agent_id());
  char speed[32];
  std::snprintf(speed, sizeof speed, "%.2f", c.relative_speed());
  log(4, "swarm-world", "collision at t=" + std::to_string(c.header().stamp()).substr(0, 6) + " s: vehicle " +
                            std::to_string(c.agent_id()) + " hit " + what + " at " + speed + " m/s");
  return true;
}

std::vector<SceneModel::ClosePair> SceneModel::closePairs() const {
  std::vector<ClosePair> out;
  if (!world_) return out;
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    for (std::size_t j = i + 1; j < vehicles_.size(); ++j) {
      const Vehicle& a = vehicles_[i];
      const Vehicle& b = vehicles_[j];
      if (!a.seen || !b.seen || a.state != VEHICLE_FLYING || b.state != VEHICLE_FLYING) continue;
      const double d = (a.position - b.position).norm();
      if (d < world_->d_uav()) out.push_back({a.id, b.id, d});
    }
  }
  return out;
}

void SceneModel::updateSeparation() {
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    for (std::size_t j = i + 1; j < vehicles_.size(); ++j) {
      const Vehicle& a = vehicles_[i];
      const Vehicle& b = vehicles_[j];
      if (!a.seen || !b.seen || a.state != VEHICLE_FLYING || b.state != VEHICLE_FLYING) continue;
      const double d = (a.position - b.position).norm();
      if (min_separation_ < 0 || d < min_separation_) {
        min_separation_ = d;
        min_pair_a_ = a.id;
        min_pair_b_ = b.id;
      }
    }
  }
}

json SceneModel::worldScene() const {
  json entities = json::array();
  if (!world_) return sceneUpdate(entities);
  json bounds = entity("bounds", 0);
  bounds["lines"].push_back(line(kLineList, boxEdges(eig(world_->bounds_min()), eig(world_->bounds_max())),
                                 color(0.6, 0.6, 0.6, 0.6), 0.03));
  entities.push_back(bounds);
  json obstacles = entity("obstacles", 0);
  const json brown = color(0.45, 0.36, 0.26, 0.95);
  for (const ObstacleInfo& o : world_->obstacles()) {
    if (o.shape() == OBSTACLE_BOX) {
      obstacles["cubes"].push_back(
          {{"pose", pose(eig(o.center()))}, {"size", size(o.size().x(), o.size().y(), o.size().z())}, {"color", brown}});
    } else {
      obstacles["cylinders"].push_back({{"pose", pose(eig(o.center()))},
                                        {"size", size(2 * o.radius(), 2 * o.radius(), o.height())},
                                        {"bottom_scale", 1.0},
                                        {"top_scale", 1.0},
                                        {"color", brown}});
    }
  }
  entities.push_back(obstacles);
  json goals = entity("goals", 0);
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    const double r = std::max(world_->goal_tolerance(), 0.05);
    goals["spheres"].push_back({{"pose", pose(vehicles_[i].goal)}, {"size", size(2 * r, 2 * r, 2 * r)},
                                {"color", agentColor(i, 0.25)}});
    goals["texts"].push_back(text(vehicles_[i].goal + Eigen::Vector3d(0, 0, r + 0.2),
                                  "goal " + std::to_string(vehicles_[i].id), 0.3));
  }
  entities.push_back(goals);
  return sceneUpdate(entities);
}

json SceneModel::vehicleScene() const {
  json entities = json::array();
  if (!world_) return sceneUpdate(entities);
  const std::vector<ClosePair> pairs = closePairs();
  const auto inPair = [&](std::uint32_t id) {
    return std::any_of(pairs.begin(), pairs.end(), [&](const ClosePair& p) { return p.a == id || p.b == id; });
  };
  const double d = world_->d_uav();
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    const Vehicle& v = vehicles_[i];
    json e = entity("vehicle/" + std::to_string(v.id), v.stamp);
    const bool alarm = inPair(v.id) || v.state == VEHICLE_CRASHED;
    e["metadata"].push_back({{"key", "state"}, {"value", vehicleStateName(v.state)}});
    e["spheres"].push_back({{"pose", pose(v.position, v.orientation)},
                            {"size", size(d, d, d)},
                            {"color", alarm ? color(0.9, 0.1, 0.1, 0.8) : agentColor(i, 0.8)}});
    e["texts"].push_back(text(v.position + Eigen::Vector3d(0, 0, d / 2 + 0.2), std::to_string(v.id), 0.35));
    entities.push_back(e);
  }
  json close = entity("close_pairs", sim_time_);
  if (!pairs.empty()) {
    std::vector<Eigen::Vector3d> segments;
    for (const ClosePair& p : pairs) {
      for (const Vehicle& v : vehicles_) {
        if (v.id == p.a || v.id == p.b) segments.push_back(v.position);
      }
    }
    close["lines"].push_back(line(kLineList, segments, kRed, 0.06));
  }
  entities.push_back(close);
  json hits = entity("collisions", sim_time_);
  for (const CollisionEvent& c : collisions_) {
    hits["spheres"].push_back({{"pose", pose(eig(c.position()))}, {"size", size(0.3, 0.3, 0.3)}, {"color", kRed}});
  }
  entities.push_back(hits);
  return sceneUpdate(entities);
}

json SceneModel::planScene() const {
  json entities = json::array();
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    const Vehicle& v = vehicles_[i];
    json e = entity("plan/" + std::to_string(v.id), sim_time_);
    if (v.trail.size() >= 2) {
      e["lines"].push_back(line(kLineStrip, {v.trail.begin(), v.trail.end()}, agentColor(i, 0.9), 0.04));
    }
    if (v.path.size() >= 2) e["lines"].push_back(line(kLineStrip, v.path, agentColor(i, 0.35), 0.03));
    if (v.trajectory.size() >= 2) e["lines"].push_back(line(kLineStrip, v.trajectory, agentColor(i, 1.0), 0.07));
    entities.push_back(e);
  }
  return sceneUpdate(entities);
}

json SceneModel::transforms(const std::vector<std::uint32_t>& ids) const {
  json transforms = json::array();
  for (const Vehicle& v : vehicles_) {
    if (!v.seen || std::find(ids.begin(), ids.end(), v.id) == ids.end()) continue;
    transforms.push_back({{"timestamp", foxgloveTime(v.stamp)},
                          {"parent_frame_id", "world"},
                          {"child_frame_id", "agent_" + std::to_string(v.id)},
                          {"translation", point(v.position)},
                          {"rotation",
                           {{"x", v.orientation.x()},
                            {"y", v.orientation.y()},
                            {"z", v.orientation.z()},
                            {"w", v.orientation.w()}}}});
  }
  return {{"transforms", transforms}};
}

json SceneModel::summary() const {
  json agents = json::array();
  for (const Vehicle& v : vehicles_) {
    agents.push_back({{"id", v.id},
                      {"state", v.agent_state ? stateName(*v.agent_state) : "unknown"},
                      {"vehicle", vehicleStateName(v.state)},
                      {"at_goal", v.at_goal},
                      {"distance_to_goal", v.distance_to_goal},
                      {"detail", v.detail},
                      {"position", point(v.position)},
                      {"stamp", v.stamp}});
  }
  json pairs = json::array();
  for (const ClosePair& p : closePairs()) pairs.push_back({{"a", p.a}, {"b", p.b}, {"distance", p.distance}});
  json out = {{"scenario", world_ ? world_->scenario() : ""},
              {"sim_time", sim_time_},
              {"realtime_factor", realtime_factor_},
              {"phase", !phase_ ? "unknown" : *phase_ == PHASE_WAITING ? "waiting" : *phase_ == PHASE_RUNNING ? "running" : "ended"},
              {"d_uav", world_ ? world_->d_uav() : 0.0},
              {"min_separation", min_separation_ < 0 ? json(nullptr) : json(min_separation_)},
              {"min_separation_pair", min_separation_ < 0 ? json::array() : json::array({min_pair_a_, min_pair_b_})},
              {"close_pairs", pairs},
              {"collisions", collisions_.size()},
              {"rejected_samples", rejected_},
              {"agents", agents}};
  return out;
}

std::optional<json> SceneModel::pointCloud(const LidarScan& s) const {
  if (world_ && std::none_of(vehicles_.begin(), vehicles_.end(), [&](const Vehicle& v) { return v.id == s.agent_id(); })) {
    return std::nullopt;
  }
  if (s.points().size() > MAX_SCAN_RAYS || !std::isfinite(s.header().stamp())) return std::nullopt;
  const std::size_t n = s.points().size();
  const std::size_t step = std::max<std::size_t>(1, (n + limits_.scan_points - 1) / std::max<std::size_t>(1, limits_.scan_points));
  std::vector<std::uint8_t> data;
  data.reserve((n / step + 1) * 12);
  for (std::size_t i = 0; i < n; i += step) {
    const Point3f& p = s.points()[i];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) continue;
    const float xyz[3] = {p.x(), p.y(), p.z()};
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(xyz);
    data.insert(data.end(), bytes, bytes + sizeof xyz);
  }
  json fields = json::array({{{"name", "x"}, {"offset", 0}, {"type", 7}},
                             {{"name", "y"}, {"offset", 4}, {"type", 7}},
                             {{"name", "z"}, {"offset", 8}, {"type", 7}}});
  return json{{"timestamp", foxgloveTime(s.header().stamp())},
              {"frame_id", "world"},
              {"pose", pose(Eigen::Vector3d::Zero())},
              {"point_stride", 12},
              {"fields", fields},
              {"data", base64(data.data(), data.size())}};
}

}  // namespace swarm::view
