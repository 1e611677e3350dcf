#pragma once
// What the world accepts of a swarm/control sample in itself, whoever sent it (who may send it for an id is
// the world node's check). No DDS here, only the IDL type, so the fuzz targets drive it with arbitrary CDR.

#include <algorithm>
#include <cmath>
#include <string>

#include "idl/world.h"

namespace swarm::sim {

// Whether every number the command asks the vehicle to fly is finite (a non-finite one from the agent that
// owns the id is a fault: the world flies that vehicle's failsafe).
inline bool finiteCommand(const ControlCommand& c) {
  const auto finite = [](const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); };
  if (c.kind() == COMMAND_SETPOINT) {
    const Setpoint& s = c.setpoint();
    return std::isfinite(s.time()) && finite(s.position()) && finite(s.velocity()) && finite(s.acceleration()) &&
           finite(s.jerk()) && std::isfinite(s.yaw()) && std::isfinite(s.yaw_rate());
  }
  const auto& w = c.rotor_speed();
  return std::all_of(w.begin(), w.end(), [](double x) { return std::isfinite(x); });
}

// "" when the command can be applied to a vehicle whose rotors reach `rotor_speed_max`, else why not.
inline std::string commandProblem(const ControlCommand& c, double rotor_speed_max) {
  if (c.kind() != COMMAND_ROTOR_SPEEDS && c.kind() != COMMAND_SETPOINT) return "unknown command kind";
  for (double w : c.rotor_speed()) {
    if (!std::isfinite(w)) return "non-finite rotor speed";
    if (w < 0.0) return "negative rotor speed";
    if (w > rotor_speed_max + 1e-6) return "rotor speed above the maximum";
  }
  if (!std::isfinite(c.header().stamp())) return "non-finite stamp";
  if (c.kind() == COMMAND_SETPOINT) {
    if (!finiteCommand(c)) return "non-finite setpoint";
    const Setpoint& s = c.setpoint();
    const auto norm = [](const Vec3& v) { return std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z()); };
    // Far beyond what a quadrotor flies, short of what would overflow the controller.
    if (norm(s.position()) > 1e6) return "setpoint position out of range";
    if (norm(s.velocity()) > 100.0 || norm(s.acceleration()) > 1e3 || norm(s.jerk()) > 1e5 ||
        std::abs(s.yaw_rate()) > 100.0) {
      return "setpoint derivatives out of range";
    }
    if (s.time() > c.header().stamp() + 1.0 || s.time() < c.header().stamp() - 1.0) {
      return "setpoint time more than 1 s from the command's stamp";
    }
  }
  return "";
}

}  // namespace swarm::sim
