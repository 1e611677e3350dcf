#pragma once
// Synthetic lidar scans of known geometry for the mapping tests: the rays of a VLP-16-like sensor are sphere
// traced against scenario obstacles, the ground plane z = 0 and optional spheres (other vehicles), without
// the simulator, so that every expected voxel follows from the geometry alone.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/scenario/scenario.hpp"
#include "common/types/lidar_scan.hpp"

namespace swarm::test {

struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

struct SyntheticLidar {
  int channels = 16;
  int azimuth_count = 360;
  double elevation_min = -15.0 * M_PI / 180, elevation_max = 15.0 * M_PI / 180;
  double range_max = 30.0;
  bool ground = true;

  LidarScanData scan(const Eigen::Vector3d& origin, const std::vector<Obstacle>& obstacles,
                     const std::vector<Sphere>& spheres = {}, std::uint64_t seq = 1) const {
    LidarScanData s;
    s.seq = seq;
    s.sensor_position = origin;
    s.channels = channels;
    s.azimuth_count = azimuth_count;
    s.elevation_min = elevation_min;
    s.elevation_max = elevation_max;
    s.azimuth_step = 2 * M_PI / azimuth_count;
    s.range_min = 0.3;
    s.range_max = range_max;
    s.ranges.assign(static_cast<std::size_t>(channels * azimuth_count), 0.0f);
    std::vector<const Obstacle*> near;
    for (const Obstacle& o : obstacles) {
      if (o.signedDistance(origin) < range_max) near.push_back(&o);
    }
    auto sdf = [&](const Eigen::Vector3d& p) {
      double d = ground ? p.z() : std::numeric_limits<double>::infinity();
      for (const Obstacle* o : near) d = std::min(d, o->signedDistance(p));
      for (const Sphere& sp : spheres) d = std::min(d, (p - sp.centre).norm() - sp.radius);
      return d;
    };
    for (int i = 0; i < channels * azimuth_count; ++i) {
      const Eigen::Vector3d dir = s.direction(i / azimuth_count, i % azimuth_count);
      double t = 0.0;
      for (int k = 0; k < 400 && t < range_max; ++k) {
        const double d = sdf(origin + t * dir);
        if (d < 1e-4) break;
        t += d;
      }
      if (t < range_max && t >= s.range_min) {
        s.ranges[static_cast<std::size_t>(i)] = static_cast<float>(t);
        s.points.push_back((origin + t * dir).cast<float>());
      }
    }
    return s;
  }
};

inline Obstacle box(const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
  Obstacle o;
  o.shape = Obstacle::Shape::kBox;
  o.center = centre;
  o.size = size;
  return o;
}

inline Obstacle cylinder(const Eigen::Vector2d& xy, double radius, double height) {
  Obstacle o;
  o.shape = Obstacle::Shape::kCylinder;
  o.center = Eigen::Vector3d(xy.x(), xy.y(), 0.5 * height);
  o.radius = radius;
  o.height = height;
  return o;
}

}  // namespace swarm::test
