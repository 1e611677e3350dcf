#pragma once
// Cascaded nonlinear quadrotor controller (100 Hz): position/velocity loop with feed-forward acceleration
// from the reference -> thrust vector (tilt-limited) -> geometric attitude control on SO(3) with yaw
// (Lee, Leok, McClamroch 2010) -> body torques -> mixer to rotor speeds through the shared allocation matrix
// (common/math/rotor_layout.hpp). When the rotors saturate, roll/pitch torque wins over yaw, and attitude
// wins over collective thrust. Plain library: no DDS, no clock.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>

#include "common/config/controller_params.hpp"
#include "common/config/vehicle_params.hpp"

namespace swarm::control {

using config::ControllerParams;

// The vehicle state the controller closes its loops on (the agent's estimate).
struct ControlState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();          // world [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // world [m/s]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // body [rad/s]
};

// A point of the reference trajectory, with derivatives for feed-forward.
struct Reference {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // [m/s^2]
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();          // [m/s^3], feeds the body-rate reference
  double yaw = 0.0;                                        // [rad]
  double yaw_rate = 0.0;                                   // [rad/s]
};

struct ControlOutput {
  std::array<double, 4> rotor_speed{};                          // [rad/s]
  Eigen::Vector3d acceleration_command = Eigen::Vector3d::Zero(); // world [m/s^2], gravity excluded
  double thrust = 0.0;                                          // collective thrust delivered [N]
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();             // body torque delivered [N m]
  bool saturated = false;                                       // the mixer had to give something up
};

// Rotor speeds realising (collective thrust, body torque) as closely as the rotors allow: roll/pitch torque
// first, then as much yaw torque as fits, then the thrust closest to the request.
struct MixResult {
  std::array<double, 4> rotor_speed{};
  double thrust = 0.0;
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
  bool saturated = false;
};
MixResult mix(const config::VehicleParams& vehicle, double thrust, const Eigen::Vector3d& torque);

class CascadedController {
 public:
  CascadedController(const ControllerParams& params, const config::VehicleParams& vehicle);

  // One control step of dt seconds.
  ControlOutput update(const ControlState& state, const Reference& reference, double dt);
  // Forgets the integral (on take-off, after a mode change).
  void reset() { integral_.setZero(); }

 private:
  ControllerParams p_;
  config::VehicleParams vehicle_;
  Eigen::Matrix3d inertia_;
  Eigen::Vector3d integral_ = Eigen::Vector3d::Zero();  // integral of the position error [m s]
};

}  // namespace swarm::control
