#pragma once
// Cascaded nonlinear quadrotor controller (100 Hz): position/velocity loop with feed-forward acceleration
// from the reference -> thrust vector (tilt-limited) -> geometric attitude control on SO(3) with yaw
// (Lee, Leok, McClamroch 2010) -> body torques -> mixer to rotor speeds through the shared allocation matrix
// (common/math/rotor_layout.hpp). When the rotors saturate, roll/pitch torque wins over yaw, and attitude
// wins over collective thrust. Plain library: no DDS, no clock.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>

#include "common/config/vehicle_params.hpp"

namespace swarm::control {

struct ControllerParams {
  double kp_xy = 6.0;           // position gain, horizontal [1/s^2]
  double kv_xy = 4.5;           // velocity gain, horizontal [1/s]
  double kp_z = 8.0;            // [1/s^2]
  double kv_z = 5.0;            // [1/s]
  double ki_xy = 0.5;           // integral gain on the horizontal position error [1/s^3]
  double ki_z = 4.0;            // integral gain on the vertical position error (payload, thrust model) [1/s^3]
  double integral_limit = 1.5;  // clamp of the integral's acceleration contribution [m/s^2]
  double integral_zone = 0.2;   // integrate only while the position error is below this (no wind-up in steps) [m]
  double k_attitude = 150.0;    // attitude gain [1/s^2] (scaled by the inertia)
  double k_rate = 22.0;         // body-rate gain [1/s] (scaled by the inertia)
  double max_tilt_deg = 35.0;   // thrust vector tilt limit [deg]
  double max_acceleration = 8.0;  // limit of the commanded acceleration's norm [m/s^2]

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.number("kp_xy", s.kp_xy, "1/s^2", 0.0, 100.0);
    v.number("kv_xy", s.kv_xy, "1/s", 0.0, 100.0);
    v.number("kp_z", s.kp_z, "1/s^2", 0.0, 100.0);
    v.number("kv_z", s.kv_z, "1/s", 0.0, 100.0);
    v.number("ki_xy", s.ki_xy, "1/s^3", 0.0, 100.0);
    v.number("ki_z", s.ki_z, "1/s^3", 0.0, 100.0);
    v.number("integral_limit", s.integral_limit, "m/s^2", 0.0, 20.0);
    v.number("integral_zone", s.integral_zone, "m", 0.0, 10.0);
    v.number("k_attitude", s.k_attitude, "1/s^2", 0.1, 1000.0);
    v.number("k_rate", s.k_rate, "1/s", 0.1, 200.0);
    v.number("max_tilt_deg", s.max_tilt_deg, "deg", 1.0, 80.0);
    v.number("max_acceleration", s.max_acceleration, "m/s^2", 0.5, 50.0);
  }
  void validate() const;
};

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
