#include "common/scenario/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "common/config/fields.hpp"
#include "common/core/random.hpp"
#include "common/types/wire_limits.hpp"

namespace swarm {
namespace {

std::string formatVec(const Eigen::VectorXd& v) {
  std::ostringstream os;
  os << "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
  os << "]";
  return os.str();
}

int lineOf(const YAML::Node& node) { return node.IsDefined() ? node.Mark().line + 1 : 0; }

// One YAML mapping being read: remembers which keys were consumed so that leftovers are refused as unknown.
class Section {
 public:
  Section(const std::string& file, std::string path, YAML::Node node, int fallback_line)
      : file_(file), path_(std::move(path)), node_(std::move(node)), line_(fallback_line) {
    if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) fail("", node_, "must be a mapping of keys to values");
    if (node_.IsDefined()) line_ = lineOf(node_);
  }

  bool has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull(); }

  YAML::Node get(const std::string& key) {
    used_.insert(key);
    if (!node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    return node_[key];
  }

  YAML::Node require(const std::string& key) {
    YAML::Node n = get(key);
    if (!n.IsDefined() || n.IsNull()) fail(key, node_, "required key is missing");
    return n;
  }

  double number(const std::string& key, const YAML::Node& n) const {
    if (!n.IsScalar()) fail(key, n, "must be a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, n, "'" + n.Scalar() + "' is not a number");
    }
    if (!std::isfinite(v)) fail(key, n, "must be a finite number, not " + n.Scalar());
    return v;
  }
  double number(const std::string& key) { return number(key, require(key)); }

  long long integer(const std::string& key, const YAML::Node& n) const {
    if (!n.IsScalar()) fail(key, n, "must be an integer");
    try {
      return n.as<long long>();
    } catch (const YAML::Exception&) {
      fail(key, n, "'" + n.Scalar() + "' is not an integer");
    }
  }
  long long integer(const std::string& key) { return integer(key, require(key)); }

  std::string text(const std::string& key) {
    YAML::Node n = require(key);
    if (!n.IsScalar() || n.Scalar().empty()) fail(key, n, "must be a non-empty string");
    return n.Scalar();
  }

  Eigen::VectorXd vector(const std::string& key, int size) { return vector(key, require(key), size); }
  Eigen::VectorXd vector(const std::string& key, const YAML::Node& n, int size) const {
    if (!n.IsSequence() || static_cast<int>(n.size()) != size) {
      fail(key, n, "must be a list of " + std::to_string(size) + " numbers");
    }
    Eigen::VectorXd v(size);
    for (int i = 0; i < size; ++i) v[i] = number(key + "[" + std::to_string(i) + "]", n[i]);
    return v;
  }

  // A [lo, hi] pair with 0 < lo <= hi.
  std::pair<double, double> positiveRange(const std::string& key) {
    const Eigen::VectorXd v = vector(key, 2);
    if (v[0] <= 0.0 || v[1] < v[0]) fail(key, node_[key], "must be [lo, hi] with 0 < lo <= hi");
    return {v[0], v[1]};
  }

  // Refuses every key that nobody asked for.
  void finish() const {
    if (!node_.IsMap()) return;
    for (const auto& kv : node_) {
      const std::string key = kv.first.Scalar();
      if (!used_.count(key)) fail(key, kv.first, "unknown key");
    }
  }

  [[noreturn]] void fail(const std::string& key, const YAML::Node& at, const std::string& reason) const {
    const int line = at.IsDefined() ? lineOf(at) : line_;
    throw ScenarioError(file_, line, join(key), reason);
  }
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const {
    throw ScenarioError(file_, line_, join(key), reason);
  }

  std::string join(const std::string& key) const {
    if (key.empty()) return path_;
    if (path_.empty()) return key;
    return key[0] == '[' ? path_ + key : path_ + "." + key;
  }
  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }

 private:
  const std::string& file_;
  std::string path_;
  YAML::Node node_;
  int line_;
  std::set<std::string> used_;
};

// Reads a config struct's fields (see common/config/fields.hpp) from a Section; absent keys keep defaults.
class FieldReader {
 public:
  explicit FieldReader(Section& section) : s_(section) {}

  void number(const char* name, double& value, const char*, double, double) {
    if (s_.has(name)) value = s_.number(name, s_.get(name));
    s_.get(name);
  }
  void integer(const char* name, int& value, const char*, int, int) {
    if (s_.has(name)) {
      const long long v = s_.integer(name, s_.get(name));
      if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
        s_.fail(name, s_.get(name), "is out of range");
      }
      value = static_cast<int>(v);
    }
    s_.get(name);
  }
  void flag(const char* name, bool& value) {
    if (s_.has(name)) {
      YAML::Node n = s_.get(name);
      try {
        value = n.as<bool>();
      } catch (const YAML::Exception&) {
        s_.fail(name, n, "must be true or false");
      }
    }
    s_.get(name);
  }
  void choice(const char* name, std::string& value, std::initializer_list<const char*>) {
    if (s_.has(name)) {
      YAML::Node n = s_.get(name);
      if (!n.IsScalar()) s_.fail(name, n, "must be a string");
      value = n.Scalar();
    }
    s_.get(name);
  }
  template <class Sub>
  void section(const char* name, Sub& sub) {
    Section inner(s_.file(), s_.join(name), s_.get(name), lineOf(s_.node()));
    FieldReader reader(inner);
    Sub::fields(sub, reader);
    inner.finish();
  }

 private:
  Section& s_;
};

template <class Params>
void readFields(Section& section, Params& params) {
  FieldReader reader(section);
  Params::fields(params, reader);
}

// Converts a struct's validate() failure into a ScenarioError at the section's line.
template <class Params>
void validateParams(const Params& params, const Section& section) {
  try {
    params.validate();
  } catch (const config::ConfigError& e) {
    // Point at the offending key's line when the file sets it, else at the section.
    int line = lineOf(section.node());
    const std::string prefix = section.join("") + ".";
    if (e.key().rfind(prefix, 0) == 0 && section.node().IsMap()) {
      YAML::Node n = section.node();
      std::stringstream rest(e.key().substr(prefix.size()));
      for (std::string part; std::getline(rest, part, '.') && n.IsMap();) n = n[part];
      if (n.IsDefined()) line = lineOf(n);
    }
    throw ScenarioError(section.file(), line, e.key(), e.reason());
  }
}

Obstacle readObstacle(Section& s) {
  Obstacle o;
  const std::string type = s.text("type");
  o.center = s.vector("center", 3);
  if (type == "box") {
    o.shape = Obstacle::Shape::kBox;
    o.size = s.vector("size", 3);
    if ((o.size.array() <= 0.0).any()) s.fail("size", s.get("size"), "every extent must be > 0");
  } else if (type == "cylinder") {
    o.shape = Obstacle::Shape::kCylinder;
    o.radius = s.number("radius");
    o.height = s.number("height");
    if (o.radius <= 0.0) s.fail("radius", s.get("radius"), "must be > 0");
    if (o.height <= 0.0) s.fail("height", s.get("height"), "must be > 0");
  } else {
    s.fail("type", s.get("type"), "'" + type + "' is not an obstacle type (box, cylinder)");
  }
  s.finish();
  return o;
}

// Smallest clearance along the vertical column from the ground up to p (take-off / landing) [m].
double columnClearance(const Scenario& sc, const Eigen::Vector3d& p, const Obstacle** nearest) {
  double best = std::numeric_limits<double>::infinity();
  const double z0 = sc.bounds.min.z();
  const int steps = std::max(1, static_cast<int>(std::ceil((p.z() - z0) / 0.02)));
  for (const Obstacle& o : sc.obstacles) {
    for (int i = 0; i <= steps; ++i) {
      const Eigen::Vector3d q(p.x(), p.y(), z0 + (p.z() - z0) * i / steps);
      const double d = o.signedDistance(q);
      if (d < best) {
        best = d;
        *nearest = &o;
      }
    }
  }
  return best;
}

void checkAgents(const Scenario& sc, const std::vector<int>& lines) {
  const double r = sc.vehicle.radius;
  for (std::size_t i = 0; i < sc.agents.size(); ++i) {
    const AgentSpec& a = sc.agents[i];
    const std::string key = "agents[" + std::to_string(i) + "]";
    const int line = lines[i];
    for (const auto& [what, p] : {std::pair<const char*, Eigen::Vector3d>{"start", a.start}, {"goal", a.goal}}) {
      if (!sc.bounds.contains(p, r)) {
        throw ScenarioError(sc.source, line, key + "." + what,
                            formatVec(p) + " is out of bounds (the vehicle's " + std::to_string(r) +
                                " m radius must fit inside world.bounds)");
      }
      const Obstacle* nearest = nullptr;
      const double clearance = columnClearance(sc, p, &nearest);
      if (clearance < r) {
        throw ScenarioError(sc.source, line, key + "." + what,
                            formatVec(p) + (clearance < 0 ? " is inside " : " is too close to ") +
                                nearest->describe() + " (the take-off/landing column needs " + std::to_string(r) +
                                " m clearance)");
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      const AgentSpec& b = sc.agents[j];
      if (a.id == b.id) {
        throw ScenarioError(sc.source, line, key + ".id",
                            "duplicate agent id " + std::to_string(a.id) + " (also agents[" + std::to_string(j) + "])");
      }
      const double min_gap = 2.0 * r + 0.1;
      if ((a.start.head<2>() - b.start.head<2>()).norm() < min_gap) {
        throw ScenarioError(sc.source, line, key + ".start",
                            "overlaps agents[" + std::to_string(j) + "].start (take-off points must be at least " +
                                std::to_string(min_gap) + " m apart)");
      }
      if ((a.goal.head<2>() - b.goal.head<2>()).norm() < min_gap) {
        throw ScenarioError(sc.source, line, key + ".goal",
                            "overlaps agents[" + std::to_string(j) + "].goal (goals must be at least " +
                                std::to_string(min_gap) + " m apart)");
      }
    }
  }
}

}  // namespace

ScenarioError::ScenarioError(std::string file, int line, std::string key, std::string reason)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + key + ": " + reason),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)),
      reason_(std::move(reason)) {}

double Obstacle::signedDistance(const Eigen::Vector3d& p) const {
  if (shape == Shape::kBox) {
    const Eigen::Vector3d q = (p - center).cwiseAbs() - 0.5 * size;
    const double outside = q.cwiseMax(0.0).norm();
    const double inside = std::min(q.maxCoeff(), 0.0);
    return outside + inside;
  }
  const double dr = (p.head<2>() - center.head<2>()).norm() - radius;
  const double dz = std::abs(p.z() - center.z()) - 0.5 * height;
  const Eigen::Vector2d q(dr, dz);
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double Obstacle::horizontalDistance(const Eigen::Vector2d& p) const {
  if (shape == Shape::kBox) {
    const Eigen::Vector2d q = (p - center.head<2>()).cwiseAbs() - 0.5 * size.head<2>();
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  }
  return (p - center.head<2>()).norm() - radius;
}

std::string Obstacle::describe() const {
  std::ostringstream os;
  if (shape == Shape::kBox) {
    os << (from_forest ? "forest box" : "box") << " at " << formatVec(center) << " size " << formatVec(size);
  } else {
    os << (from_forest ? "forest tree" : "cylinder") << " at " << formatVec(center) << " radius " << radius;
  }
  return os.str();
}

bool Bounds::contains(const Eigen::Vector3d& p, double margin) const {
  return (p.array() >= min.array() + margin).all() && (p.array() <= max.array() - margin).all();
}

std::vector<std::uint32_t> Scenario::agentIds() const {
  std::vector<std::uint32_t> ids;
  for (const AgentSpec& a : agents) ids.push_back(a.id);
  return ids;
}

const AgentSpec* Scenario::findAgent(std::uint32_t id) const {
  for (const AgentSpec& a : agents) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

double Scenario::obstacleDistance(const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Obstacle& o : obstacles) best = std::min(best, o.signedDistance(p));
  return best;
}

std::vector<Obstacle> generateForest(const ForestSpec& spec, std::uint64_t seed, const Bounds& bounds,
                                     const std::vector<AgentSpec>& agents, const std::string& source) {
  // Its own stream, so that adding agents' random choices elsewhere never changes the forest.
  Rng rng = Rng::forStream(seed, 0xF0'4E'57ULL);
  std::vector<Obstacle> trees;
  trees.reserve(static_cast<std::size_t>(spec.count));
  const long long max_draws = 1000LL * std::max(spec.count, 1);
  long long draws = 0;
  while (static_cast<int>(trees.size()) < spec.count) {
    if (++draws > max_draws) {
      throw ScenarioError(source, 0, "world.forest",
                          "could place only " + std::to_string(trees.size()) + " of " + std::to_string(spec.count) +
                              " trees while keeping " + std::to_string(spec.clearance) +
                              " m clear around every start and goal");
    }
    Obstacle t;
    t.shape = Obstacle::Shape::kCylinder;
    t.from_forest = true;
    const double x = rng.uniform(spec.min.x(), spec.max.x());
    const double y = rng.uniform(spec.min.y(), spec.max.y());
    t.radius = rng.uniform(spec.radius_min, spec.radius_max);
    t.height = rng.uniform(spec.height_min, spec.height_max);
    t.center = Eigen::Vector3d(x, y, bounds.min.z() + 0.5 * t.height);
    bool clear = true;
    for (const AgentSpec& a : agents) {
      if (t.horizontalDistance(a.start.head<2>()) < spec.clearance ||
          t.horizontalDistance(a.goal.head<2>()) < spec.clearance) {
        clear = false;
        break;
      }
    }
    if (clear) trees.push_back(t);
  }
  return trees;
}

namespace {

// world.forest: how many trees where, their sizes and the clearance they keep (generateForest plants them).
ForestSpec readForest(Section& f) {
  ForestSpec spec;
  const long long count = f.integer("count");
  if (count < 0 || count > static_cast<long long>(wire::kMaxObstacles)) {
    f.fail("count", f.get("count"), "must be in [0, " + std::to_string(wire::kMaxObstacles) + "]");
  }
  spec.count = static_cast<int>(count);
  spec.min = f.vector("min", 2);
  spec.max = f.vector("max", 2);
  if ((spec.max.array() <= spec.min.array()).any()) f.fail("max", f.get("max"), "every coordinate must exceed min's");
  std::tie(spec.radius_min, spec.radius_max) = f.positiveRange("radius");
  std::tie(spec.height_min, spec.height_max) = f.positiveRange("height");
  if (f.has("clearance")) {
    spec.clearance = f.number("clearance");
    if (spec.clearance < 0) f.fail("clearance", f.get("clearance"), "must be >= 0");
  } else {
    f.get("clearance");
  }
  f.finish();
  return spec;
}

// One entry of agents: its id, priority, start, goal and optional guidance waypoints (inside `bounds`).
AgentSpec readAgent(Section& a, const Bounds& bounds) {
  AgentSpec spec;
  const long long id = a.integer("id");
  if (id < 1 || id > 0x7fffffff) a.fail("id", a.get("id"), "must be an integer in [1, 2147483647] (0 is the world)");
  spec.id = static_cast<std::uint32_t>(id);
  const long long priority = a.integer("priority");
  if (priority < -1000000 || priority > 1000000) a.fail("priority", a.get("priority"), "must be in [-1e6, 1e6]");
  spec.priority = static_cast<int>(priority);
  spec.start = a.vector("start", 3);
  spec.goal = a.vector("goal", 3);
  if (a.has("guidance")) {
    const YAML::Node g = a.get("guidance");
    if (!g.IsSequence()) a.fail("guidance", g, "must be a list of [x, y] waypoints (may be empty)");
    if (g.size() > wire::kMaxWaypoints - 2) {
      a.fail("guidance", g, "at most " + std::to_string(wire::kMaxWaypoints - 2) + " waypoints");
    }
    spec.guidance.emplace();
    for (std::size_t k = 0; k < g.size(); ++k) {
      const std::string key = "guidance[" + std::to_string(k) + "]";
      const Eigen::Vector2d w = a.vector(key, g[k], 2);
      if (!bounds.contains(Eigen::Vector3d(w.x(), w.y(), spec.goal.z()), 0.0)) {
        a.fail(key, g[k], formatVec(Eigen::Vector3d(w.x(), w.y(), spec.goal.z())) + " is out of world.bounds");
      }
      spec.guidance->push_back(w);
    }
  }
  a.finish();
  return spec;
}

}  // namespace

Scenario parseScenario(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(source, e.mark.line + 1, "(file)", "not valid YAML: " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw ScenarioError(source, 0, "(file)", "is empty");

  Scenario sc;
  sc.source = source;
  Section top(source, "", root, 1);
  sc.name = top.text("name");
  {
    const long long seed = top.integer("seed", top.require("seed"));
    if (seed < 0) top.fail("seed", top.get("seed"), "must be >= 0");
    sc.seed = static_cast<std::uint64_t>(seed);
  }

  // vehicle: first, every geometric check below needs its radius.
  Section vehicle(source, "vehicle", top.get("vehicle"), 1);
  readFields(vehicle, sc.vehicle);
  vehicle.finish();
  validateParams(sc.vehicle, vehicle);

  Section world(source, "world", top.require("world"), 1);
  {
    Section b(source, "world.bounds", world.require("bounds"), 1);
    sc.bounds.min = b.vector("min", 3);
    sc.bounds.max = b.vector("max", 3);
    b.finish();
    for (int i = 0; i < 3; ++i) {
      if (sc.bounds.max[i] <= sc.bounds.min[i]) b.fail("max", b.get("max"), "every coordinate must exceed min's");
    }
  }
  if (YAML::Node obstacles = world.get("obstacles"); obstacles.IsDefined() && !obstacles.IsNull()) {
    if (!obstacles.IsSequence()) world.fail("obstacles", obstacles, "must be a list");
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      Section o(source, "world.obstacles[" + std::to_string(i) + "]", obstacles[i], lineOf(obstacles));
      sc.obstacles.push_back(readObstacle(o));
    }
  }
  if (world.has("forest")) {
    Section f(source, "world.forest", world.get("forest"), 1);
    sc.forest = readForest(f);
  }
  readFields(world, sc.world);
  world.finish();
  validateParams(sc.world, world);

  YAML::Node agents = top.require("agents");
  if (!agents.IsSequence()) top.fail("agents", agents, "must be a list");
  if (agents.size() == 0) top.fail("agents", agents, "must list at least one agent");
  if (agents.size() > wire::kMaxAgents) {
    top.fail("agents", agents, "at most " + std::to_string(wire::kMaxAgents) + " agents are supported");
  }
  std::vector<int> agent_lines;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    Section a(source, "agents[" + std::to_string(i) + "]", agents[i], lineOf(agents));
    sc.agents.push_back(readAgent(a, sc.bounds));
    agent_lines.push_back(lineOf(agents[i]));
  }

  Section mission(source, "mission", top.get("mission"), 1);
  readFields(mission, sc.mission);
  mission.finish();
  validateParams(sc.mission, mission);

  Section planner(source, "planner", top.get("planner"), 1);
  readFields(planner, sc.planner);
  planner.finish();
  validateParams(sc.planner, planner);
  top.finish();

  checkAgents(sc, agent_lines);
  if (sc.forest) {
    std::vector<Obstacle> trees = generateForest(*sc.forest, sc.seed, sc.bounds, sc.agents, source);
    sc.obstacles.insert(sc.obstacles.end(), trees.begin(), trees.end());
  }
  if (sc.obstacles.size() > wire::kMaxObstacles) {
    throw ScenarioError(source, 0, "world.obstacles",
                        std::to_string(sc.obstacles.size()) + " obstacles with the forest's; at most " +
                            std::to_string(wire::kMaxObstacles) + " are supported (swarm/world lists each)");
  }
  return sc;
}

Scenario loadScenarioFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ScenarioError(path, 0, "(file)", "is a directory, not a file");
  std::ifstream in(path);
  if (!in) throw ScenarioError(path, 0, "(file)", "cannot be read (missing or no permission)");
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ScenarioError(path, 0, "(file)", "read error");
  return parseScenario(text.str(), path);
}

}  // namespace swarm
