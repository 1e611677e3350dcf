#pragma once
// The quadrotor's rotor layout and its allocation matrix, shared by the world (rotor speeds -> wrench) and
// the agent's mixer (wrench -> rotor speeds), so the two can never disagree. "X" configuration, body frame
// x forward, y left, z up; rotor i sits at arm_length from the centre at 45 degrees between the axes:
//   0 front-left (+x,+y)  CCW     1 rear-left (-x,+y)  CW
//   2 rear-right (-x,-y)  CCW     3 front-right (+x,-y) CW
// A CCW rotor's drag torque yaws the body clockwise (-z). See idl/world.idl (ControlCommand).

#include <Eigen/Core>

#include <array>

#include "common/config/vehicle_params.hpp"

namespace swarm {

// Maps squared rotor speeds [w0^2 .. w3^2] to [collective thrust (N), torque x, y, z (N m)] in the body frame.
inline Eigen::Matrix4d allocationMatrix(const config::VehicleParams& v) {
  const double kf = v.thrust_coefficient;
  const double km = v.moment_coefficient;
  const double l = v.arm_length / std::sqrt(2.0);
  Eigen::Matrix4d a;
  // clang-format off
  a <<  kf,      kf,      kf,      kf,
        l * kf,  l * kf, -l * kf, -l * kf,
       -l * kf,  l * kf,  l * kf, -l * kf,
       -km,      km,     -km,      km;
  // clang-format on
  return a;
}

// Body-frame rotor positions [m].
inline std::array<Eigen::Vector3d, 4> rotorPositions(const config::VehicleParams& v) {
  const double l = v.arm_length / std::sqrt(2.0);
  return {Eigen::Vector3d(l, l, 0), Eigen::Vector3d(-l, l, 0), Eigen::Vector3d(-l, -l, 0), Eigen::Vector3d(l, -l, 0)};
}

}  // namespace swarm
