#pragma once
// A VLP-16-style spinning lidar cast with ODE rays against the world's space (obstacles, ground, other
// vehicles). All rays of a revolution are cast at one instant from the sensor pose; returns come back in the
// world frame. Not thread-safe on a shared space: cast from the thread that steps the physics.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

#include "common/config/world_params.hpp"
#include "common/core/random.hpp"
#include "common/types/lidar_scan.hpp"

struct dxSpace;
struct dxGeom;

namespace swarm::sim {

class Lidar {
 public:
  Lidar(const config::LidarParams& params, dxSpace* space);
  ~Lidar();
  Lidar(const Lidar&) = delete;
  Lidar& operator=(const Lidar&) = delete;

  // Casts one revolution from `sensor_position` with `sensor_orientation` (sensor -> world), ignoring
  // `exclude` (the carrying vehicle's own geom). Range noise is drawn from `rng` when configured.
  void scan(const Eigen::Vector3d& sensor_position, const Eigen::Quaterniond& sensor_orientation, dxGeom* exclude,
            Rng& rng, LidarScanData& out);

  // Distance along one world-frame ray to the first surface, or +infinity within range_max.
  double castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, dxGeom* exclude);

  const config::LidarParams& params() const { return params_; }

 private:
  // Broad phase for one scan: the geoms within range, binned by the world-frame azimuth sector their
  // bounding sphere covers as seen from the sensor, so that each ray is narrow-phased (dCollide) only against
  // the few geoms in its sector. Geoms without a bounding box (the ground plane) go in `unbounded_`.
  void buildSectors(const Eigen::Vector3d& origin, dxGeom* exclude);

  static constexpr int kSectors = 720;
  config::LidarParams params_;
  dxSpace* space_;
  dxGeom* ray_;
  std::vector<Eigen::Vector3d> directions_;  // sensor frame, ray order
  std::vector<std::vector<dxGeom*>> sectors_;
  std::vector<dxGeom*> everywhere_;          // bounded geoms around the sensor itself: in every sector
  std::vector<dxGeom*> unbounded_;
};

}  // namespace swarm::sim
