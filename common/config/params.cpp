#include <cmath>

#include "common/config/controller_params.hpp"
#include "common/config/fields.hpp"
#include "common/config/planner_params.hpp"
#include "common/config/vehicle_params.hpp"
#include "common/config/world_params.hpp"
#include "common/types/wire_limits.hpp"

namespace swarm::config {

double VehicleParams::hoverRotorSpeed() const { return std::sqrt(mass * gravity / (4.0 * thrust_coefficient)); }

void VehicleParams::validate() const {
  validateRanges(*this, "vehicle");
  const double max_thrust = 4.0 * thrust_coefficient * rotor_speed_max * rotor_speed_max;
  if (max_thrust < 1.5 * mass * gravity) {
    throw ConfigError("vehicle.rotor_speed_max",
                      "the rotors lift at most " + std::to_string(max_thrust) + " N, less than 1.5 x the weight (" +
                          std::to_string(mass * gravity) + " N)");
  }
  if (radius < arm_length) {
    throw ConfigError("vehicle.radius_m", "the collision radius must enclose the rotors (arm_length_m)");
  }
}

int LidarParams::azimuthCount() const { return static_cast<int>(std::lround(360.0 / azimuth_step_deg)); }

void LidarParams::validate() const {
  validateRanges(*this, "world.lidar");
  if (elevation_max_deg < elevation_min_deg) {
    throw ConfigError("world.lidar.elevation_max_deg", "must not be below elevation_min_deg");
  }
  if (channels > 1 && elevation_max_deg == elevation_min_deg) {
    throw ConfigError("world.lidar.elevation_max_deg", "several channels need distinct elevations");
  }
  if (range_min >= range_max) throw ConfigError("world.lidar.range_min_m", "must be below range_max_m");
  const double turns = 360.0 / azimuth_step_deg;
  if (std::abs(turns - std::round(turns)) > 1e-6) {
    throw ConfigError("world.lidar.azimuth_step_deg", "must divide 360 degrees evenly");
  }
  const auto rays = static_cast<std::size_t>(channels) * static_cast<std::size_t>(azimuthCount());
  if (rays > wire::kMaxScanRays) {
    throw ConfigError("world.lidar.azimuth_step_deg",
                      std::to_string(channels) + " channels x " + std::to_string(azimuthCount()) + " azimuths = " +
                          std::to_string(rays) + " rays, more than a swarm/lidar sample carries (" +
                          std::to_string(wire::kMaxScanRays) + ")");
  }
}

int WorldParams::substeps() const { return static_cast<int>(std::lround(physics_rate_hz / control_rate_hz)); }

void WorldParams::validate() const {
  validateRanges(*this, "world");
  const double ratio = physics_rate_hz / control_rate_hz;
  if (std::abs(ratio - std::round(ratio)) > 1e-9) {
    throw ConfigError("world.physics_rate_hz", "must be an integer multiple of control_rate_hz");
  }
  if (lidar.rate_hz > control_rate_hz) throw ConfigError("world.lidar.rate_hz", "must not exceed control_rate_hz");
  const double per_scan = control_rate_hz / lidar.rate_hz;
  if (std::abs(per_scan - std::round(per_scan)) > 1e-9) {
    throw ConfigError("world.lidar.rate_hz", "control_rate_hz must be an integer multiple of it");
  }
  lidar.validate();
}

void MissionParams::validate() const { validateRanges(*this, "mission"); }

void ControllerParams::validate() const { validateRanges(*this, "planner.controller"); }

void MappingParams::validate() const {
  validateRanges(*this, "planner.mapping");
  if (esdf_size_xy + 2 * esdf_max_distance > local_size_xy) {
    throw ConfigError("planner.mapping.esdf_size_xy_m",
                      "the distance field's box plus its margin must fit inside local_size_xy_m");
  }
  if (band_max <= band_min_above_ground) {
    throw ConfigError("planner.mapping.band_max_m", "must be above band_min_above_ground_m");
  }
}

void RrtParams::validate() const { validateRanges(*this, "planner.rrt"); }

void BackEndParams::validate() const {
  validateRanges(*this, "planner.optimizer");
  if (separation_margin > peer_margin) {
    throw ConfigError("planner.optimizer.separation_margin_m",
                      "must not exceed peer_margin_m (the check would refuse what the reciprocal term aims for)");
  }
}

void PlannerParams::validate() const {
  validateRanges(*this, "planner");
  mapping.validate();
  rrt.validate();
  optimizer.validate();
}

}  // namespace swarm::config
