#pragma once
// What the world accepts of a swarm/control sample in itself, whoever sent it (who may send it for an id is
// the world node's check). No DDS here, only the IDL type, so the fuzz targets drive it with arbitrary CDR.

#include <algorithm>
#include <cmath>
#include <string>

#include "idl/world.h"

namespace swarm::sim {

inline bool finiteRotorSpeeds(const ControlCommand& c) {
  const auto& w = c.rotor_speed();
  return std::all_of(w.begin(), w.end(), [](double x) { return std::isfinite(x); });
}

// "" when the command can be applied to a vehicle whose rotors reach `rotor_speed_max`, else why not.
inline std::string commandProblem(const ControlCommand& c, double rotor_speed_max) {
  for (double w : c.rotor_speed()) {
    if (!std::isfinite(w)) return "non-finite rotor speed";
    if (w < 0.0) return "negative rotor speed";
    if (w > rotor_speed_max + 1e-6) return "rotor speed above the maximum";
  }
  if (!std::isfinite(c.header().stamp())) return "non-finite stamp";
  return "";
}

}  // namespace swarm::sim
