#pragma once
// Conversions between the IDL's small types and Eigen, for the node layers (the only code that sees both).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <optional>

#include "common/types/vehicle_mode.hpp"
#include "idl/agent.h"
#include "idl/common.h"
#include "idl/world.h"

namespace swarm::dds {

inline Vec3 toIdl(const Eigen::Vector3d& e) {
  Vec3 v;
  v.x(e.x());
  v.y(e.y());
  v.z(e.z());
  return v;
}

inline Quat toIdl(const Eigen::Quaterniond& q) {
  Quat o;
  o.w(q.w());
  o.x(q.x());
  o.y(q.y());
  o.z(q.z());
  return o;
}

inline Eigen::Vector3d toEigen(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Quaterniond toEigen(const Quat& q) { return {q.w(), q.x(), q.y(), q.z()}; }

inline bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
inline bool finite(const Quat& q) {
  return std::isfinite(q.w()) && std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z());
}

// A vehicle's mode on the wire (swarm/ground_truth's state) and back, by name; nullopt for a value the IDL does
// not name (a received sample's is checked with it).
inline VehicleState toIdl(VehicleMode m) {
  switch (m) {
    case VehicleMode::kLanded: return VEHICLE_LANDED;
    case VehicleMode::kFlying: return VEHICLE_FLYING;
    case VehicleMode::kFailsafe: return VEHICLE_FAILSAFE;
    case VehicleMode::kCrashed: return VEHICLE_CRASHED;
    case VehicleMode::kLost: return VEHICLE_LOST;
  }
  return VEHICLE_LOST;
}
inline std::optional<VehicleMode> vehicleModeOf(VehicleState s) {
  switch (s) {
    case VEHICLE_LANDED: return VehicleMode::kLanded;
    case VEHICLE_FLYING: return VehicleMode::kFlying;
    case VEHICLE_FAILSAFE: return VehicleMode::kFailsafe;
    case VEHICLE_CRASHED: return VehicleMode::kCrashed;
    case VEHICLE_LOST: return VehicleMode::kLost;
  }
  return std::nullopt;
}

// An agent's state (swarm/status's) by the report's and the view's name ("starting", "taking_off", "flying",
// "goal_reached", "landing", "landed", "emergency", "failed"); nullptr for a value the IDL does not name.
inline const char* agentStateName(AgentState s) {
  switch (s) {
    case AGENT_STARTING:
      return "starting";
    case AGENT_TAKING_OFF:
      return "taking_off";
    case AGENT_FLYING:
      return "flying";
    case AGENT_GOAL_REACHED:
      return "goal_reached";
    case AGENT_LANDING:
      return "landing";
    case AGENT_LANDED:
      return "landed";
    case AGENT_EMERGENCY:
      return "emergency";
    case AGENT_FAILED:
      return "failed";
  }
  return nullptr;
}

}  // namespace swarm::dds
