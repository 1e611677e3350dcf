// The lidar against geometry: every ray of a scan (noise off) matches the analytic distance to a box, a
// cylinder, the ground and another vehicle to 1e-6 m, from a rotated sensor, with points in the world frame.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "simulator/physics/physics_world.hpp"
#include "simulator/sensors/lidar.hpp"

namespace swarm::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Ray o + t d (|d| = 1) against an axis-aligned box: slab method.
double rayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Obstacle& b) {
  double t0 = -kInf, t1 = kInf;
  for (int k = 0; k < 3; ++k) {
    const double lo = b.center[k] - 0.5 * b.size[k], hi = b.center[k] + 0.5 * b.size[k];
    if (std::abs(d[k]) < 1e-15) {
      if (o[k] < lo || o[k] > hi) return kInf;
      continue;
    }
    double a = (lo - o[k]) / d[k], c = (hi - o[k]) / d[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  return (t0 <= t1 && t0 >= 0) ? t0 : kInf;
}

// Ray against an upright finite cylinder: the side (quadratic in x, y) and the two caps.
double rayCylinder(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Obstacle& c) {
  double best = kInf;
  const double zlo = c.center.z() - 0.5 * c.height, zhi = c.center.z() + 0.5 * c.height;
  const Eigen::Vector2d p = o.head<2>() - c.center.head<2>();
  const Eigen::Vector2d q = d.head<2>();
  const double a = q.squaredNorm(), b = 2 * p.dot(q), cc = p.squaredNorm() - c.radius * c.radius;
  const double disc = b * b - 4 * a * cc;
  if (a > 1e-15 && disc >= 0) {
    for (double t : {(-b - std::sqrt(disc)) / (2 * a), (-b + std::sqrt(disc)) / (2 * a)}) {
      const double z = o.z() + t * d.z();
      if (t >= 0 && z >= zlo && z <= zhi) best = std::min(best, t);
    }
  }
  if (std::abs(d.z()) > 1e-15) {
    for (double zc : {zlo, zhi}) {
      const double t = (zc - o.z()) / d.z();
      if (t >= 0 && (o.head<2>() + t * q - c.center.head<2>()).norm() <= c.radius) best = std::min(best, t);
    }
  }
  return best;
}

double raySphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c, double r) {
  const Eigen::Vector3d m = o - c;
  const double b = m.dot(d), cc = m.squaredNorm() - r * r;
  const double disc = b * b - cc;
  if (disc < 0) return kInf;
  const double t = -b - std::sqrt(disc);
  return t >= 0 ? t : kInf;
}

double rayGround(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double z0) {
  if (d.z() >= 0) return kInf;
  return (z0 - o.z()) / d.z();
}

TEST(Lidar, EveryRayMatchesTheAnalyticDistance) {
  Scenario sc;
  sc.bounds.min = Eigen::Vector3d(-40, -40, 0);
  sc.bounds.max = Eigen::Vector3d(40, 40, 10);
  Obstacle box;
  box.center = Eigen::Vector3d(6, 1, 1.5);
  box.size = Eigen::Vector3d(2, 3, 3);
  Obstacle cyl;
  cyl.shape = Obstacle::Shape::kCylinder;
  cyl.center = Eigen::Vector3d(-3, 5, 2);
  cyl.radius = 0.6;
  cyl.height = 4;
  sc.obstacles = {box, cyl};
  AgentSpec me, peer;
  me.id = 1;
  me.start = Eigen::Vector3d(0, 0, 1);
  peer.id = 2;
  peer.start = Eigen::Vector3d(0, -4, 1);
  sc.agents = {me, peer};
  sc.world.lidar.range_max = 25.0;
  sc.world.lidar.range_min = 0.0;
  PhysicsWorld physics(sc);
  const Eigen::Vector3d peer_at(0.5, -4, 2.1);
  physics.teleport(1, peer_at, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0);
  Lidar lidar(sc.world.lidar, physics.space());

  const Eigen::Vector3d sensor(0.2, -0.3, 2.0);
  const Eigen::Quaterniond q = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX());
  physics.teleport(0, sensor - q * Eigen::Vector3d(0, 0, 0.05), q, Eigen::Vector3d::Zero(), 0.0);
  Rng rng(1);
  LidarScanData scan;
  lidar.scan(sensor, q, physics.vehicleGeom(0), rng, scan);

  ASSERT_EQ(scan.channels, 16);
  ASSERT_EQ(scan.azimuth_count, 360);
  ASSERT_EQ(scan.ranges.size(), 16u * 360u);
  int hits_box = 0, hits_cyl = 0, hits_peer = 0, hits_ground = 0, misses = 0;
  std::size_t point = 0;
  for (int c = 0; c < scan.channels; ++c) {
    for (int a = 0; a < scan.azimuth_count; ++a) {
      const std::size_t i = static_cast<std::size_t>(c * scan.azimuth_count + a);
      const Eigen::Vector3d d = q * scan.direction(c, a);
      const double tb = rayBox(sensor, d, box), tc = rayCylinder(sensor, d, cyl);
      const double tp = raySphere(sensor, d, peer_at, sc.vehicle.radius), tg = rayGround(sensor, d, 0.0);
      const double expected = std::min({tb, tc, tp, tg});
      if (expected > sc.world.lidar.range_max) {
        EXPECT_EQ(scan.ranges[i], 0.0f) << "ray " << i << " should miss";
        ++misses;
        continue;
      }
      // Ranges travel as float; compare the double cast directly too.
      EXPECT_NEAR(lidar.castRay(sensor, d, physics.vehicleGeom(0)), expected, 1e-6) << "ray " << i;
      EXPECT_NEAR(scan.ranges[i], expected, 1e-6 * expected + 1e-6) << "ray " << i;
      ASSERT_LT(point, scan.points.size());
      const Eigen::Vector3d p = scan.points[point++].cast<double>();
      EXPECT_NEAR((p - (sensor + expected * d)).norm(), 0.0, 1e-5) << "ray " << i;
      if (expected == tb) ++hits_box;
      else if (expected == tc) ++hits_cyl;
      else if (expected == tp) ++hits_peer;
      else ++hits_ground;
    }
  }
  EXPECT_EQ(point, scan.points.size());
  // The scene is seen at all: every kind of target got rays.
  EXPECT_GT(hits_box, 50);
  EXPECT_GT(hits_cyl, 10);
  EXPECT_GT(hits_peer, 3);
  EXPECT_GT(hits_ground, 100);
  EXPECT_GT(misses, 100);
}

TEST(Lidar, RangeNoiseIsGaussianWithTheConfiguredSigma) {
  Scenario sc;
  sc.bounds.min = Eigen::Vector3d(-40, -40, 0);
  sc.bounds.max = Eigen::Vector3d(40, 40, 10);
  AgentSpec me;
  me.id = 1;
  sc.agents = {me};
  sc.world.lidar.range_noise_sigma = 0.05;
  sc.world.lidar.range_min = 0.0;
  Obstacle far;
  far.center = Eigen::Vector3d(10, 0, 2);
  far.size = Eigen::Vector3d(1, 200, 200);  // a wall at x = 9.5
  sc.obstacles = {far};
  PhysicsWorld physics(sc);
  Lidar lidar(sc.world.lidar, physics.space());
  Rng rng(3);
  LidarScanData scan;
  const Eigen::Vector3d sensor(0, 0, 5);  // high enough that the lowest channel meets the wall before the ground
  lidar.scan(sensor, Eigen::Quaterniond::Identity(), physics.vehicleGeom(0), rng, scan);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int c = 0; c < scan.channels; ++c) {
    for (int a = 0; a < 30; ++a) {  // azimuths within +-30 deg face the wall
      for (int s : {a, scan.azimuth_count - 1 - a}) {
        const Eigen::Vector3d d = scan.direction(c, s);
        const double truth = 9.5 / d.x();
        const double err = scan.ranges[static_cast<std::size_t>(c * scan.azimuth_count + s)] - truth;
        sum += err;
        sum2 += err * err;
        ++n;
      }
    }
  }
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(sigma, 0.05, 0.005);
}

}  // namespace
}  // namespace swarm::sim
