#pragma once
// The world server's simulation settings (scenario section `world:`, besides bounds/obstacles/forest) and
// its lidar model (`world: {lidar: ...}`).

namespace swarm::config {

struct LidarParams {
  int channels = 16;                    // vertical channels
  double elevation_min_deg = -15.0;     // lowest channel above the horizontal plane [deg]
  double elevation_max_deg = 15.0;      // highest channel [deg]
  double azimuth_step_deg = 1.0;        // horizontal resolution [deg]
  double range_min = 0.3;               // returns closer than this are dropped [m]
  double range_max = 30.0;              // [m]
  double range_noise_sigma = 0.0;       // Gaussian range noise, 1 sigma [m]
  double rate_hz = 10.0;                // scans per second of sim time [Hz]
  double mount_height = 0.05;           // sensor origin above the vehicle's centre, body z [m]

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.integer("channels", s.channels, "", 1, 128);
    v.number("elevation_min_deg", s.elevation_min_deg, "deg", -90.0, 90.0);
    v.number("elevation_max_deg", s.elevation_max_deg, "deg", -90.0, 90.0);
    v.number("azimuth_step_deg", s.azimuth_step_deg, "deg", 0.05, 90.0);
    v.number("range_min_m", s.range_min, "m", 0.0, 10.0);
    v.number("range_max_m", s.range_max, "m", 0.5, 500.0);
    v.number("range_noise_sigma_m", s.range_noise_sigma, "m", 0.0, 1.0);
    v.number("rate_hz", s.rate_hz, "Hz", 0.1, 100.0);
    v.number("mount_height_m", s.mount_height, "m", -1.0, 1.0);
  }

  int azimuthCount() const;             // rays per channel over 360 degrees
  void validate() const;
};

struct WorldParams {
  double physics_rate_hz = 400.0;       // ODE steps per second of sim time [Hz], a multiple of the control rate
  double control_rate_hz = 100.0;       // control ticks (clock, commands, ground truth) per second [Hz]
  double failsafe_timeout_s = 0.5;      // sim time without commands before a vehicle goes to failsafe [s]
  double lost_agent_timeout_s = 5.0;    // lockstep: wall time an agent may stay silent before it is lost [s]
  double start_timeout_s = 60.0;        // wall time the world waits for every agent to join [s]
  double takeoff_zone_radius = 1.0;     // ground contact within this distance of a start/goal is no collision [m]
  LidarParams lidar;

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.number("physics_rate_hz", s.physics_rate_hz, "Hz", 400.0, 10000.0);
    v.number("control_rate_hz", s.control_rate_hz, "Hz", 10.0, 1000.0);
    v.number("failsafe_timeout_s", s.failsafe_timeout_s, "s", 0.05, 10.0);
    v.number("lost_agent_timeout_s", s.lost_agent_timeout_s, "s", 0.1, 600.0);
    v.number("start_timeout_s", s.start_timeout_s, "s", 1.0, 3600.0);
    v.number("takeoff_zone_radius_m", s.takeoff_zone_radius, "m", 0.0, 10.0);
    v.section("lidar", s.lidar);
  }

  // Physics steps per control tick (the physics rate must be an integer multiple of the control rate).
  int substeps() const;
  void validate() const;
};

struct MissionParams {
  double timeout_s = 120.0;             // sim time after which the mission ends unsuccessfully [s]
  double goal_tolerance_m = 0.5;        // distance to the goal that counts as reached [m]
  bool land_at_goal = false;            // land once the goal is reached (else hover there)
  double reference_clearance_m = 0.25;  // the report's shortest reference path keeps the vehicle's sphere this
                                        // far from every obstacle surface (shortest_path_m) [m]

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.number("timeout_s", s.timeout_s, "s", 1.0, 86400.0);
    v.number("goal_tolerance_m", s.goal_tolerance_m, "m", 0.01, 10.0);
    v.flag("land_at_goal", s.land_at_goal);
    v.number("reference_clearance_m", s.reference_clearance_m, "m", 0.0, 10.0);
  }
  void validate() const;
};

}  // namespace swarm::config
