#include "agent/replay/tick_dump.hpp"

#include <cmath>

namespace swarm::agent {
namespace {

using nlohmann::json;

json point(const Eigen::Vector3d& p) { return json::array({p.x(), p.y(), p.z()}); }
json point(const Eigen::Vector2d& p) { return json::array({p.x(), p.y()}); }

template <class Curve>
json samples(const Curve& c, double step = 0.05) {
  json out = json::array();
  if (c.empty()) return out;
  for (double t = c.startTime(); t <= c.endTime() + 1e-9; t += step) {
    const Eigen::Vector3d p = c.evaluate(t);
    out.push_back({t, p.x(), p.y(), p.z()});
  }
  return out;
}

json controlPoints(const UniformBSpline& s) {
  json out = json::array();
  for (const Eigen::Vector3d& p : s.controlPoints()) out.push_back(point(p));
  return out;
}

}  // namespace

std::optional<json> dumpTick(const AgentCore& core, const TickInput& in) {
  const planning::AgentPlanner* planner = core.planner();
  if (planner == nullptr || std::abs(planner->lastBackEnd().time - in.time) > 1e-9) return std::nullopt;
  json j;
  j["agent"] = core.id();
  j["tick"] = in.tick;
  j["time"] = in.time;
  j["position"] = point(in.own.position);
  j["velocity"] = point(in.own.velocity);

  // What the agent knew of the obstacles: its 2-D grid's occupied cells (centres) and the cell size.
  const mapping::GlobalGrid2D& grid = core.perception().grid();
  json& known = j["grid"];
  known["cell"] = grid.cellSize();
  known["occupied"] = json::array();
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      if (grid.cell({x, y}) == mapping::Cell::kOccupied) known["occupied"].push_back(point(grid.centerOf({x, y})));
    }
  }

  const planning::FrontEndRun& fe = planner->lastFrontEnd();
  json& front = j["front_end"];
  front["time"] = fe.time;
  front["trigger"] = fe.trigger;
  front["reason"] = fe.decision.reason;
  front["status"] = front_end::statusName(fe.decision.plan.status);
  front["searches"] = fe.decision.searches;
  front["iterations"] = fe.decision.plan.iterations;
  front["nodes"] = fe.decision.plan.nodes;
  front["tree"]["nodes"] = json::array();
  for (const Eigen::Vector2d& p : fe.decision.plan.tree_nodes) front["tree"]["nodes"].push_back(point(p));
  front["tree"]["parents"] = fe.decision.plan.tree_parents;
  front["path"] = json::array();
  for (const Eigen::Vector2d& p : fe.decision.plan.path) front["path"].push_back(point(p));
  j["guidance"] = json::array();
  for (const Eigen::Vector3d& p : planner->path().waypoints) j["guidance"].push_back(point(p));

  const planning::BackEndRun& be = planner->lastBackEnd();
  const back_end::OptimizationResult& o = be.result.optimization;
  json& back = j["back_end"];
  back["safe"] = be.result.safe;
  back["detail"] = be.result.detail;
  back["min_snap"] = samples(be.result.polynomial);
  json& opt = back["optimizer"];
  opt["initial_control_points"] = controlPoints(o.initial);
  opt["control_points"] = controlPoints(o.spline);
  opt["initial"] = samples(o.initial);
  opt["result"] = samples(o.spline);
  opt["initial_cost"] = o.initial_cost;
  opt["cost"] = o.cost;
  opt["evaluations"] = o.evaluations;
  opt["evaluation_costs"] = o.evaluation_costs;
  opt["message"] = o.message;
  opt["terms"] = {{"endpoint", o.terms[0]},
                  {"obstacle", o.terms[1]},
                  {"reciprocal", o.terms[2]},
                  {"quadratic", o.terms[3]},
                  {"limits", o.terms[4]}};
  opt["min_obstacle_distance"] = std::isfinite(o.min_obstacle_distance) ? json(o.min_obstacle_distance) : json();
  opt["min_peer_distance"] = std::isfinite(o.min_peer_distance) ? json(o.min_peer_distance) : json();
  j["peers"] = json::array();
  for (const planning::PeerState& p : in.peers) {
    json peer = {{"id", p.id}, {"live", p.live}, {"position", point(p.position)}, {"priority", p.priority}};
    if (p.trajectory.version > 0) peer["trajectory"] = samples(p.trajectory.spline);
    if (p.path.version > 0) {
      peer["path"] = json::array();
      for (const Eigen::Vector3d& w : p.path.waypoints) peer["path"].push_back(point(w));
    }
    j["peers"].push_back(std::move(peer));
  }
  return j;
}

}  // namespace swarm::agent
