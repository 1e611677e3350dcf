#pragma once
// The cascaded controller's gains and limits (common/control/controller.hpp), scenario section
// `planner: {controller: {...}}`. The world's failsafe autopilot flies with the defaults.

namespace swarm::config {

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

}  // namespace swarm::config
