#pragma once
// A vehicle's mode, as the world flies it and as its agent and the watchers learn it from swarm/ground_truth:
// one type for the world (simulator/), the agent (agent/) and the tools. On the wire it is the IDL's
// VehicleState (VEHICLE_LANDED, ...); common/dds/convert.hpp converts between the two by name, never by cast.

namespace swarm {

enum class VehicleMode {
  kLanded,  // on the ground, rotors stopped
  kFlying,
  kFailsafe,  // hovering then landing on its own (no commands)
  kCrashed,   // hit something: rotors stopped, out of the mission
  kLost       // its agent was declared lost: failsafe behaviour, out of the mission
};

// "landed", "flying", "failsafe", "crashed", "lost" (the report's and the logs' words).
inline const char* vehicleModeName(VehicleMode m) {
  switch (m) {
    case VehicleMode::kLanded:
      return "landed";
    case VehicleMode::kFlying:
      return "flying";
    case VehicleMode::kFailsafe:
      return "failsafe";
    case VehicleMode::kCrashed:
      return "crashed";
    case VehicleMode::kLost:
      return "lost";
  }
  return "unknown";
}

}  // namespace swarm
