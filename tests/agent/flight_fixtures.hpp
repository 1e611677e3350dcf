#pragma once
// What the in-process flight tests fly: one vehicle in an empty 100 x 100 x 20 m world, and a 1.5 m/s circle
// of radius 2 m at 2 m height as a controller reference with all its derivatives.

#include <cmath>

#include "common/control/controller.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::test {

inline Scenario oneVehicle() {
  Scenario sc;
  sc.bounds.min = Eigen::Vector3d(-50, -50, 0);
  sc.bounds.max = Eigen::Vector3d(50, 50, 20);
  AgentSpec a;
  a.id = 1;
  sc.agents.push_back(a);
  return sc;
}

constexpr double kCircleRadius = 2.0, kCircleSpeed = 1.5, kCircleRate = kCircleSpeed / kCircleRadius;

inline control::Reference circle(double t) {
  const double radius = kCircleRadius, w = kCircleRate;
  control::Reference r;
  r.position = Eigen::Vector3d(radius * std::cos(w * t), radius * std::sin(w * t), 2.0);
  r.velocity = Eigen::Vector3d(-radius * w * std::sin(w * t), radius * w * std::cos(w * t), 0.0);
  r.acceleration = Eigen::Vector3d(-radius * w * w * std::cos(w * t), -radius * w * w * std::sin(w * t), 0.0);
  r.jerk = Eigen::Vector3d(radius * w * w * w * std::sin(w * t), -radius * w * w * w * std::cos(w * t), 0.0);
  return r;
}

}  // namespace swarm::test
