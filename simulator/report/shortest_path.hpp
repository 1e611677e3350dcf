#pragma once
// The report's reference for "how well": the shortest 2-D path from an agent's start to its goal on the true
// map at its flight height, keeping the vehicle's sphere a stated clearance from every obstacle.
//
// Definition. Every obstacle whose vertical extent reaches the band the vehicle's sphere sweeps at its flight
// height becomes its cross-section grown by the vehicle radius plus the clearance: an upright cylinder of
// radius a becomes a disk of radius a + r + c, an axis-aligned box a rectangle with rounded corners (the
// rectangle grown by r + c). The path is the shortest curve for the vehicle's centre from start to goal that
// enters none of these grown shapes and stays inside the scenario's bounds shrunk by r. Touching a shape's
// boundary is allowed (the sphere then keeps exactly the clearance).
//
// Method (exact up to floating point): such a shortest path consists of straight segments tangent to the
// grown shapes and arcs along their boundaries. A rounded rectangle is the convex hull of four disks at its
// corners, so every shape is a set of disks; the visibility graph of their tangent points (start and goal to
// every disk, every pair of disks: two outer and two inner tangents), joined by the arcs between neighbouring
// tangent points on each disk, holds the shortest path, found with Dijkstra. Segments and arcs are checked
// against the exact shapes. No DDS, no world state: obstacles in, length out.

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "common/scenario/scenario.hpp"

namespace swarm::sim {

struct ShortestPath {
  double length = 0.0;                  // [m]
  std::vector<Eigen::Vector2d> points;  // start, tangent points (arcs sampled every ~0.1 m), goal [m]
};

struct ShortestPathQuery {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  double z_low = 0.0, z_high = 0.0;  // obstacles reaching into this height band count [m]
  double grow = 0.0;                 // vehicle radius + clearance [m]
  double inset = 0.0;                // the centre keeps this far inside the bounds (vehicle radius) [m]
};

// The shortest path, or nullopt when start or goal lies inside a grown obstacle or outside the bounds, or the
// goal cannot be reached.
std::optional<ShortestPath> shortestPath2D(const std::vector<Obstacle>& obstacles, const Bounds& bounds,
                                           const ShortestPathQuery& query);

// The query for one agent of a scenario: flight height band from its start and goal heights, grown by the
// vehicle radius plus `clearance` [m].
ShortestPathQuery queryFor(const Scenario& scenario, const AgentSpec& agent, double clearance);

}  // namespace swarm::sim
