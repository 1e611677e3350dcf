#pragma once
// The quadrotor's physical model, shared by the world (which flies it) and the agent (whose controller and
// planner model it). Scenario section `vehicle:`. The collision radius is defined here and nowhere else.

namespace swarm::config {

struct VehicleParams {
  double mass = 1.5;                    // [kg]
  double arm_length = 0.225;            // centre to rotor axis [m]
  double radius = 0.25;                 // collision sphere radius [m]
  double inertia_xx = 0.029;            // [kg m^2]
  double inertia_yy = 0.029;            // [kg m^2]
  double inertia_zz = 0.055;            // [kg m^2]
  double thrust_coefficient = 8.55e-6;  // k_f: rotor thrust = k_f * w^2 [N / (rad/s)^2]
  double moment_coefficient = 1.37e-7;  // k_m: rotor drag torque = k_m * w^2 [N m / (rad/s)^2]
  double motor_time_constant = 0.02;    // first-order rotor speed lag [s]
  double rotor_speed_max = 1100.0;      // [rad/s]
  double linear_drag = 0.25;            // translational drag force per speed [N / (m/s)]
  double angular_drag = 0.003;          // rotational drag torque per body rate [N m / (rad/s)]
  double gravity = 9.81;                // [m/s^2]

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.number("mass_kg", s.mass, "kg", 0.05, 100.0);
    v.number("arm_length_m", s.arm_length, "m", 0.02, 2.0);
    v.number("radius_m", s.radius, "m", 0.05, 3.0);
    v.number("inertia_xx", s.inertia_xx, "kg m^2", 1e-5, 100.0);
    v.number("inertia_yy", s.inertia_yy, "kg m^2", 1e-5, 100.0);
    v.number("inertia_zz", s.inertia_zz, "kg m^2", 1e-5, 100.0);
    v.number("thrust_coefficient", s.thrust_coefficient, "N/(rad/s)^2", 1e-9, 1e-2);
    v.number("moment_coefficient", s.moment_coefficient, "N m/(rad/s)^2", 1e-11, 1e-3);
    v.number("motor_time_constant_s", s.motor_time_constant, "s", 1e-4, 1.0);
    v.number("rotor_speed_max", s.rotor_speed_max, "rad/s", 10.0, 1e5);
    v.number("linear_drag", s.linear_drag, "N/(m/s)", 0.0, 100.0);
    v.number("angular_drag", s.angular_drag, "N m/(rad/s)", 0.0, 10.0);
    v.number("gravity", s.gravity, "m/s^2", 0.0, 100.0);
  }

  // Rotor speed that carries the vehicle's weight on four rotors [rad/s].
  double hoverRotorSpeed() const;
  // Ranges, and that the rotors can lift the vehicle with margin (thrust-to-weight >= 1.5). Throws ConfigError.
  void validate() const;
};

}  // namespace swarm::config
