#include "simulator/node/world_description.hpp"

namespace swarm::sim {
namespace {

Vec3 vec(const Eigen::Vector3d& v) {
  Vec3 out;
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
  return out;
}

}  // namespace

WorldDescription describeWorld(const Scenario& sc) {
  WorldDescription w;
  w.agent_id(0);
  w.header().stamp(0.0);
  w.header().seq(1);
  w.scenario(sc.name);
  w.bounds_min(vec(sc.bounds.min));
  w.bounds_max(vec(sc.bounds.max));
  w.d_uav(sc.planner.d_uav);
  w.goal_tolerance(sc.mission.goal_tolerance_m);
  w.vehicle_radius(sc.vehicle.radius);
  double height = 0.0;
  for (const AgentSpec& a : sc.agents) {
    AgentInfo info;
    info.agent_id(a.id);
    info.priority(a.priority);
    info.start(vec(a.start));
    info.goal(vec(a.goal));
    w.agents().push_back(info);
    height += a.start.z();
  }
  w.flight_height(sc.agents.empty() ? 0.0 : height / static_cast<double>(sc.agents.size()));
  for (const Obstacle& o : sc.obstacles) {
    ObstacleInfo info;
    const bool box = o.shape == Obstacle::Shape::kBox;
    info.shape(box ? OBSTACLE_BOX : OBSTACLE_CYLINDER);
    info.center(vec(o.center));
    info.size(vec(box ? o.size : Eigen::Vector3d::Zero()));
    info.radius(box ? 0.0 : o.radius);
    info.height(box ? 0.0 : o.height);
    w.obstacles().push_back(info);
  }
  return w;
}

}  // namespace swarm::sim
