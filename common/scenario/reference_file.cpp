#include "common/scenario/reference_file.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace swarm {

UniformBSpline loadReferenceFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot be read");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(path + ": not valid JSON: " + e.what());
  }
  auto fail = [&](const std::string& key, const std::string& why) -> void {
    throw std::invalid_argument(path + ": " + key + ": " + why);
  };
  if (!j.is_object()) fail("(file)", "must be a JSON object");
  for (const auto& [key, value] : j.items()) {
    (void)value;
    if (key != "order" && key != "knot_interval_s" && key != "start_offset_s" && key != "control_points") {
      fail(key, "unknown key");
    }
  }
  if (!j.contains("order") || !j["order"].is_number_integer()) fail("order", "required integer");
  const int order = j["order"];
  if (order < 2 || order > 10) fail("order", "must be in [2, 10]");
  if (!j.contains("knot_interval_s") || !j["knot_interval_s"].is_number()) fail("knot_interval_s", "required number");
  const double dt = j["knot_interval_s"];
  if (!std::isfinite(dt) || dt <= 0.0 || dt > 10.0) fail("knot_interval_s", "must be in (0, 10]");
  double offset = 0.0;
  if (j.contains("start_offset_s")) {
    if (!j["start_offset_s"].is_number()) fail("start_offset_s", "must be a number");
    offset = j["start_offset_s"];
    if (!std::isfinite(offset) || offset < 0.0) fail("start_offset_s", "must be finite and >= 0");
  }
  if (!j.contains("control_points") || !j["control_points"].is_array()) fail("control_points", "required list");
  const auto& cps = j["control_points"];
  if (cps.size() < static_cast<std::size_t>(order) || cps.size() > 100000) {
    fail("control_points", "needs between `order` and 100000 points");
  }
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < cps.size(); ++i) {
    const auto& p = cps[i];
    const std::string key = "control_points[" + std::to_string(i) + "]";
    if (!p.is_array() || p.size() != 3) fail(key, "must be [x, y, z]");
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) {
      if (!p[static_cast<std::size_t>(k)].is_number()) fail(key, "must hold numbers");
      v[k] = p[static_cast<std::size_t>(k)];
      if (!std::isfinite(v[k])) fail(key, "must be finite");
    }
    points.push_back(v);
  }
  return UniformBSpline(points, order, offset, dt);
}

UniformBSpline shifted(const UniformBSpline& s, double origin) {
  return UniformBSpline(s.controlPoints(), s.order(), s.startTime() + origin, s.knotInterval());
}

}  // namespace swarm
