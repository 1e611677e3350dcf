#pragma once
// A minimum-jerk rest-to-rest blend from a to b over T seconds (s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5), as a
// controller reference with its derivatives; used for take-off and by test fixtures. Peak speed is
// 1.875 |b - a| / T.

#include <Eigen/Core>

#include <algorithm>

#include "common/control/controller.hpp"

namespace swarm::control {

// The reference at time t since the blend started (held at a before, at b after).
inline Reference minimumJerk(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double T, double t) {
  const double tau = std::clamp(t / T, 0.0, 1.0);
  const bool moving = t > 0.0 && t < T;
  const double s = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
  Reference r;
  r.position = a + s * (b - a);
  if (moving) {
    r.velocity = 30 * tau * tau * (1 - tau) * (1 - tau) / T * (b - a);
    r.acceleration = 60 * tau * (1 - tau) * (1 - 2 * tau) / (T * T) * (b - a);
    r.jerk = 60 * (1 - 6 * tau + 6 * tau * tau) / (T * T * T) * (b - a);
  }
  return r;
}

}  // namespace swarm::control
