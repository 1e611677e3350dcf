#pragma once
// One lidar revolution as plain data (the world produces it, the agent consumes it; the DDS nodes convert it
// to and from swarm::LidarScan). Ray i: channel i / azimuth_count, azimuth index i % azimuth_count.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace swarm {

struct LidarScanData {
  std::uint32_t agent_id = 0;
  std::uint64_t seq = 0;                       // 1, 2, ... per vehicle
  double stamp = 0.0;                          // sim time of the scan [s]
  Eigen::Vector3d sensor_position = Eigen::Vector3d::Zero();       // world frame [m]
  Eigen::Quaterniond sensor_orientation = Eigen::Quaterniond::Identity();  // sensor -> world
  int channels = 0;
  int azimuth_count = 0;
  double elevation_min = 0.0;                  // [rad]
  double elevation_max = 0.0;                  // [rad]
  double azimuth_step = 0.0;                   // [rad]
  double range_min = 0.0;                      // [m]
  double range_max = 0.0;                      // [m]
  std::vector<float> ranges;                   // channels * azimuth_count [m]; 0 = no return
  std::vector<Eigen::Vector3f> points;         // returns in the world frame [m]

  double elevation(int channel) const {
    return channels > 1 ? elevation_min + channel * (elevation_max - elevation_min) / (channels - 1) : elevation_min;
  }
  // Unit ray direction in the sensor frame.
  Eigen::Vector3d direction(int channel, int azimuth_index) const {
    const double el = elevation(channel);
    const double az = azimuth_index * azimuth_step;
    return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
  }
};

}  // namespace swarm
