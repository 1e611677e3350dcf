// Perception on synthetic scans of known geometry (tests/agent/synthetic_scan.hpp): occupancy and carving,
// moving vehicles, the distance field against the analytic distance, projection and inflation, bounded memory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "agent/mapping/perception.hpp"
#include "common/scenario/scenario.hpp"
#include "simulator/physics/physics_world.hpp"
#include "simulator/sensors/lidar.hpp"
#include "tests/agent/synthetic_scan.hpp"

namespace swarm::mapping {
namespace {

using test::box;
using test::cylinder;
using test::Sphere;
using test::SyntheticLidar;

constexpr double kRadius = 0.25;  // vehicle radius

Perception makePerception(const config::MappingParams& p = {}, Eigen::Vector3d min = {-20, -20, 0},
                          Eigen::Vector3d max = {20, 20, 5}) {
  return Perception(p, 0.5, min, max, kRadius);
}

Occupancy voxelAt(const Perception& m, const Eigen::Vector3d& p) { return m.local().state(m.local().indexOf(p)); }

// The true distance from p to the nearest surface: obstacles and the ground.
double trueDistance(const std::vector<Obstacle>& obs, const Eigen::Vector3d& p) {
  double d = p.z();
  for (const Obstacle& o : obs) d = std::min(d, o.signedDistance(p));
  return d;
}
// How much farther the second-nearest surface is (small near the medial axis, where the gradient turns).
double ridgeMargin(const std::vector<Obstacle>& obs, const Eigen::Vector3d& p) {
  std::vector<double> d = {p.z()};
  for (const Obstacle& o : obs) d.push_back(o.signedDistance(p));
  std::sort(d.begin(), d.end());
  return d[1] - d[0];
}

TEST(Mapping, BoxAndCylinderAreOccupiedAndTheSpaceInFrontIsFree) {
  const std::vector<Obstacle> world = {box({6, 0, 2}, {2, 2, 4}), cylinder({4, 5}, 0.5, 4)};
  Perception m = makePerception();
  SyntheticLidar lidar;
  const Eigen::Vector3d origin(0, 0, 1);
  for (int i = 0; i < 3; ++i) m.integrate(lidar.scan(origin, world, {}, i + 1), {});

  // The faces the sensor sees: the box's front at x = 5, the cylinder's side towards the sensor.
  EXPECT_EQ(voxelAt(m, {4.95, 0.0, 1.0}), Occupancy::kOccupied);
  EXPECT_EQ(voxelAt(m, {4.95, 0.5, 1.5}), Occupancy::kOccupied);
  const Eigen::Vector3d cyl_front = Eigen::Vector3d(4, 5, 1) - 0.45 * Eigen::Vector3d(4, 5, 0).normalized();
  EXPECT_EQ(voxelAt(m, cyl_front), Occupancy::kOccupied);
  // In front: free; behind the box (occluded): unknown.
  for (double x : {1.0, 2.5, 4.0, 4.7}) EXPECT_EQ(voxelAt(m, {x, 0.0, 1.0}), Occupancy::kFree) << x;
  EXPECT_EQ(voxelAt(m, {2.0, 2.5, 1.0}), Occupancy::kFree);
  EXPECT_EQ(voxelAt(m, {8.0, 0.0, 1.0}), Occupancy::kUnknown);

  // The same on the 2-D grid and in OctoMap.
  const GlobalGrid2D& g = m.grid();
  EXPECT_EQ(g.cell(g.cellOf({5.1, 0.0})), Cell::kOccupied);
  EXPECT_EQ(g.cell(g.cellOf({3.0, 0.0})), Cell::kFree);
  EXPECT_EQ(g.cell(g.cellOf({9.0, 0.0})), Cell::kUnknown);
  EXPECT_TRUE(m.persistent().occupied({4.95, 0.0, 1.0}));
  EXPECT_FALSE(m.persistent().occupied({3.0, 0.0, 1.0}));
  EXPECT_TRUE(m.clearance().segmentFree2D({0, 0}, {3.5, 0}));
  EXPECT_FALSE(m.clearance().segmentFree2D({0, 0}, {8, 0}));
}

TEST(Mapping, AVehiclePassingThroughTheScanLeavesNoObstacle) {
  const std::vector<Obstacle> world = {box({10, 0, 2}, {1, 6, 4})};
  Perception m = makePerception();
  SyntheticLidar lidar;
  const Eigen::Vector3d origin(0, 0, 1);
  std::uint64_t seq = 0;
  // A peer of radius 0.3 crosses the field of view 4 m ahead at 1.5 m/s, seen by 20 scans (not masked: the
  // agent is not told where it is).
  bool seen_occupied = false;
  for (int i = 0; i < 20; ++i) {
    const Sphere peer{{4.0, -1.5 + 0.15 * i, 1.0}, 0.3};
    m.integrate(lidar.scan(origin, world, {peer}, ++seq), {});
    seen_occupied = seen_occupied || voxelAt(m, peer.centre - Eigen::Vector3d(0.25, 0, 0)) == Occupancy::kOccupied;
  }
  EXPECT_TRUE(seen_occupied) << "the peer was never mapped: the test would prove nothing";
  for (int i = 0; i < 10; ++i) m.integrate(lidar.scan(origin, world, {}, ++seq), {});
  // Nothing of the peer remains, in any layer; the wall behind it is there.
  for (double y = -1.5; y <= 1.5; y += 0.1) {
    for (double x = 3.5; x <= 4.5; x += 0.1) {
      EXPECT_NE(voxelAt(m, {x, y, 1.0}), Occupancy::kOccupied) << x << " " << y;
      EXPECT_FALSE(m.persistent().occupied({x, y, 1.0})) << x << " " << y;
    }
    EXPECT_NE(m.grid().cell(m.grid().cellOf({4.0, y})), Cell::kOccupied) << y;
  }
  EXPECT_EQ(voxelAt(m, {9.45, 0.0, 1.0}), Occupancy::kOccupied);
}

TEST(Mapping, ReportedPeersAreMaskedOutOfTheScan) {
  Perception m = makePerception();
  SyntheticLidar lidar;
  const Sphere peer{{3.0, 0.0, 1.0}, 0.3};
  const ScanUpdate u = m.integrate(lidar.scan({0, 0, 1}, {}, {peer}), {peer.centre});
  EXPECT_GT(u.dropped_peer, 10);
  EXPECT_NE(voxelAt(m, {2.75, 0.0, 1.0}), Occupancy::kOccupied);
  EXPECT_EQ(voxelAt(m, {2.0, 0.0, 1.0}), Occupancy::kFree);
}

TEST(Mapping, OwnBodyAndOutOfRangeReturnsAreDropped) {
  config::MappingParams p;
  p.max_range = 8.0;
  Perception m = makePerception(p);
  SyntheticLidar lidar;
  const std::vector<Obstacle> world = {box({12, 0, 2}, {1, 4, 4}), box({0.2, 0, 1.0}, {0.1, 0.1, 0.1})};
  m.integrate(lidar.scan({0, 0, 1}, world), {});
  EXPECT_NE(voxelAt(m, {11.45, 0.0, 1.0}), Occupancy::kOccupied);  // beyond max_range ...
  EXPECT_EQ(voxelAt(m, {7.5, 0.0, 1.0}), Occupancy::kFree);        // ... its ray carved to max_range
  EXPECT_NE(voxelAt(m, {0.2, 0.0, 1.0}), Occupancy::kOccupied);    // own body
}

// The distance field is computed when first asked, for the last scan, once per scan at most.
// Near-ray thinning (mapping.near_ray_thinning, the default) leaves out only misses near the sensor, where the
// rays are denser than the voxels: no voxel ends up freer than with every ray, and nearly every voxel that
// every ray sees free is seen free. A flight past obstacles, with a wall that moves away half-way.
TEST(Mapping, NearRayThinningNeverMakesAVoxelFreerAndSeesNearlyAllOfTheFreeSpace) {
  config::MappingParams all_rays;
  all_rays.near_ray_thinning = false;
  Perception thinned = makePerception(), full = makePerception(all_rays);
  SyntheticLidar lidar;
  const std::vector<Obstacle> before = {box({3, 1, 2}, {0.4, 3, 4}), cylinder({6, -2}, 0.4, 4),
                                        cylinder({9, 1.5}, 0.3, 4)};
  std::vector<Obstacle> after = before;
  after[0] = box({3, 4, 2}, {0.4, 3, 4});
  std::uint64_t seq = 0;
  for (int k = 0; k < 30; ++k) {
    const Eigen::Vector3d at(0.1 * k, 0.05 * k, 1.0 + 0.01 * k);
    const LidarScanData scan = lidar.scan(at, k < 15 ? before : after, {}, ++seq);
    thinned.integrate(scan, {});
    full.integrate(scan, {});
  }
  ASSERT_EQ(thinned.local().windowMin(), full.local().windowMin());
  const mapping::VoxelIndex lo = full.local().windowMin(), n = full.local().windowSize();
  std::size_t free_full = 0, free_thinned = 0, freer = 0;
  for (int x = lo.x(); x < lo.x() + n.x(); ++x) {
    for (int y = lo.y(); y < lo.y() + n.y(); ++y) {
      for (int z = lo.z(); z < lo.z() + n.z(); ++z) {
        const mapping::VoxelIndex v(x, y, z);
        const double a = thinned.local().logOdds(v), b = full.local().logOdds(v);
        freer += a < b - 1e-9;
        free_full += b < 0;
        free_thinned += a < 0;
      }
    }
  }
  std::printf("free voxels: %zu with every ray, %zu thinned\n", free_full, free_thinned);
  EXPECT_EQ(freer, 0u);
  ASSERT_GT(free_full, 10000u);
  EXPECT_LT(free_thinned, free_full) << "the thinned map is the full one: did any ray skip its near part?";
  EXPECT_GT(static_cast<double>(free_thinned), 0.97 * static_cast<double>(free_full))
      << free_thinned << " of " << free_full << " free voxels";
}

TEST(Mapping, TheDistanceFieldIsComputedOnDemandForTheLastScan) {
  const std::vector<Obstacle> near_wall = {box({2.0, 0, 2}, {1, 4, 4})};  // its face at x = 1.5
  const std::vector<Obstacle> far_wall = {box({4.0, 0, 2}, {1, 4, 4})};   // at x = 3.5
  Perception m = makePerception();
  SyntheticLidar lidar;
  std::uint64_t seq = 0;
  m.integrate(lidar.scan({0, 0, 1}, near_wall, {}, ++seq), {});
  EXPECT_EQ(m.field().computed(), 0u) << "a scan alone computes no field";
  // 1 m in front of the wall, 1.5 m above the floor.
  const double d_near = m.clearance().distance({0.5, 0, 1.5});
  EXPECT_EQ(m.field().computed(), 1u);
  EXPECT_NEAR(d_near, 1.0, 0.25);
  EXPECT_EQ(m.clearance().distance({0.5, 0, 1.5}), d_near);
  EXPECT_EQ(m.field().computed(), 1u) << "a second query reuses the field";
  // The near wall moves away: the first scans after it are never asked about, the query sees the last one.
  for (int i = 0; i < 12; ++i) m.integrate(lidar.scan({0, 0, 1}, far_wall, {}, ++seq), {});
  EXPECT_EQ(m.field().computed(), 1u);
  m.clearance().refreshField();
  EXPECT_EQ(m.field().computed(), 2u);
  EXPECT_GT(m.clearance().distance({0.5, 0, 1.5}), 1.45);  // the floor is nearest now: the near wall is gone
  EXPECT_EQ(m.field().computed(), 2u);
}

TEST(Mapping, DistanceAndGradientMatchTheAnalyticDistanceWithinOneVoxel) {
  const std::vector<Obstacle> world = {box({1.5, 0, 2}, {1, 2, 4}), cylinder({-1.5, 0.5}, 0.6, 4)};
  Perception m = makePerception();
  SyntheticLidar lidar;
  // Scans from around the obstacles so that every face is seen; the last one from the centre of the circle.
  std::uint64_t seq = 0;
  for (int k = 0; k < 12; ++k) {
    const double a = 2 * M_PI * k / 12;
    for (double z : {0.8, 2.0})
      m.integrate(lidar.scan({4.5 * std::cos(a), 4.5 * std::sin(a), z}, world, {}, ++seq), {});
  }
  m.integrate(lidar.scan({0, -3, 1.5}, world, {}, ++seq), {});
  const Clearance& c = m.clearance();
  const double voxel = m.local().voxel();
  int checked = 0, grad_checked = 0;
  double worst = 0, worst_grad = 0, sum_grad = 0;
  for (double x = -4; x <= 4; x += 0.37) {
    for (double y = -4; y <= 4; y += 0.41) {
      for (double z = 0.5; z <= 3.0; z += 0.43) {
        const Eigen::Vector3d p(x, y, z);
        const double truth = trueDistance(world, p);
        if (truth > c.maxDistance() - voxel || truth < voxel) continue;  // the surface layer: see below
        Eigen::Vector3d g;
        const double d = c.distance(p, &g);
        worst = std::max(worst, std::abs(d - truth));
        EXPECT_LE(std::abs(d - truth), voxel + 1e-6) << p.transpose() << ": " << d << " vs " << truth;
        ++checked;
        if (truth > 2 * voxel && ridgeMargin(world, p) > 3 * voxel) {
          const double h = 1e-4;
          Eigen::Vector3d gt;
          for (int a = 0; a < 3; ++a) {
            Eigen::Vector3d e = Eigen::Vector3d::Zero();
            e[a] = h;
            gt[a] = (trueDistance(world, p + e) - trueDistance(world, p - e)) / (2 * h);
          }
          worst_grad = std::max(worst_grad, (g - gt).norm());
          sum_grad += (g - gt).norm();
          EXPECT_LT((g - gt).norm(), 0.6) << p.transpose() << " esdf " << g.transpose() << " true " << gt.transpose();
          ++grad_checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 500);
  EXPECT_GT(grad_checked, 300);
  std::printf("distance: %d points, worst error %.3f m; gradient: %d points, mean error %.3f, worst %.3f\n", checked,
              worst, grad_checked, sum_grad / grad_checked, worst_grad);
  EXPECT_LT(sum_grad / grad_checked, 0.15);
  // The gradient is the interpolant's: finite differences of distance() agree with it.
  const Eigen::Vector3d p(0.33, -1.71, 1.27);
  Eigen::Vector3d g;
  c.distance(p, &g);
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[a] = 1e-5;
    EXPECT_NEAR(g[a], (c.distance(p + e) - c.distance(p - e)) / 2e-5, 1e-3);
  }
  // Inside an obstacle the distance is negative; outside the box it saturates.
  const VoxelIndex face = m.local().indexOf({0.99, 0, 1.5});
  ASSERT_EQ(m.local().state(face), Occupancy::kOccupied);
  EXPECT_LT(c.distance(m.local().centerOf(face)), 0.0);
  EXPECT_DOUBLE_EQ(c.distance({30, 30, 3}), c.maxDistance());
  EXPECT_NEAR(c.distance({30, 30, 1}), 1.0, 1e-12);  // the floor is exact
}

TEST(Mapping, ProjectionTakesTheHeightBandAndInflates) {
  config::MappingParams p;
  p.inflation_margin = 0.25;  // with the 0.25 m radius: 0.5 m, one 0.5 m cell
  Perception m = makePerception(p);
  SyntheticLidar lidar;
  // A pole in the band, a kerb below the band (0.2 m high), a sign above it (4.2-4.6 m).
  const std::vector<Obstacle> world = {box({4.25, 0.25, 2}, {0.5, 0.5, 4}), box({4.25, -4.25, 0.1}, {0.5, 0.5, 0.2}),
                                       box({3.75, 4.25, 4.4}, {0.5, 0.5, 0.4})};
  for (int i = 0; i < 3; ++i) m.integrate(lidar.scan({0, 0, 1}, world, {}, i + 1), {});
  const GlobalGrid2D& g = m.grid();
  const Eigen::Vector2i pole = g.cellOf({4.25, 0.25});
  EXPECT_EQ(g.cell(pole), Cell::kOccupied);
  EXPECT_NE(g.cell(g.cellOf({4.25, -4.25})), Cell::kOccupied);  // below the band
  EXPECT_NE(g.cell(g.cellOf({3.75, 4.25})), Cell::kOccupied);   // above the band
  // Occupied cells are the pole's (its faces lie on cell borders, so a neighbour may hold a face voxel).
  // Inflation by 0.5 m with 0.5 m cells: exactly the 8-neighbourhood of every occupied cell is blocked.
  int occupied = 0;
  for (int dx = -3; dx <= 3; ++dx) {
    for (int dy = -3; dy <= 3; ++dy) {
      const Eigen::Vector2i c = pole + Eigen::Vector2i(dx, dy);
      if (g.cell(c) != Cell::kOccupied) continue;
      ++occupied;
      EXPECT_LE(std::max(std::abs(dx), std::abs(dy)), 1) << dx << " " << dy;
    }
  }
  EXPECT_GE(occupied, 1);
  for (int dx = -4; dx <= 4; ++dx) {
    for (int dy = -4; dy <= 4; ++dy) {
      const Eigen::Vector2i c = pole + Eigen::Vector2i(dx, dy);
      bool near_occupied = false;
      for (int ex = -1; ex <= 1; ++ex)
        for (int ey = -1; ey <= 1; ++ey)
          near_occupied = near_occupied || g.cell(c + Eigen::Vector2i(ex, ey)) == Cell::kOccupied;
      EXPECT_EQ(g.blocked(c), near_occupied) << dx << " " << dy;
    }
  }
}

// The 2-D cells are re-derived only where the band under them can read differently: a scan that changes no
// voxel's state (unknown, free, occupied) re-derives none, and the grid is what it was.
TEST(Mapping, ProjectionReDerivesOnlyCellsWhoseBandChanged) {
  Perception m = makePerception();
  SyntheticLidar lidar;
  const std::vector<Obstacle> world = {box({4.25, 0.25, 2}, {0.5, 0.5, 4}), cylinder({-3, 3}, 0.4, 4)};
  const ScanUpdate first = m.integrate(lidar.scan({0, 0, 1}, world, {}, 1), {});
  EXPECT_GT(first.cells, 100);
  const int occupied = m.grid().count(Cell::kOccupied), free = m.grid().count(Cell::kFree);
  ASSERT_GT(occupied, 0);
  const ScanUpdate again = m.integrate(lidar.scan({0, 0, 1}, world, {}, 2), {});
  EXPECT_EQ(again.columns, first.columns) << "the same columns are observed";
  EXPECT_EQ(again.cells, 0);
  EXPECT_EQ(m.grid().count(Cell::kOccupied), occupied);
  EXPECT_EQ(m.grid().count(Cell::kFree), free);
  // Half a metre on, the rays cross voxels they missed before (far out they pass more than a voxel apart):
  // the cells over those, not the whole footprint.
  const ScanUpdate moved = m.integrate(lidar.scan({0.5, 0, 1}, world, {}, 3), {});
  EXPECT_GT(moved.cells, 0);
  EXPECT_LT(moved.cells, first.cells);
  EXPECT_EQ(m.grid().cell(m.grid().cellOf({4.25, 0.25})), Cell::kOccupied);
}

TEST(Mapping, GridInflationAndSegmentsFollowCellChanges) {
  GlobalGrid2D g({0, 0}, {10, 10}, 0.5, 0.9);
  const Eigen::Vector2i c = g.cellOf({5.2, 5.2});
  EXPECT_TRUE(g.pointFree({5.2, 5.2}));  // unknown counts as free
  g.set(c, Cell::kOccupied);
  EXPECT_FALSE(g.pointFree({5.2, 5.2}));
  EXPECT_FALSE(g.pointFree({5.2 + 1.0, 5.2}));  // gap 0.5 < 0.9
  EXPECT_TRUE(g.pointFree({5.2 + 1.6, 5.2}));   // gap 1.0
  EXPECT_FALSE(g.segmentFree({1, 5.2}, {9, 5.2}));
  EXPECT_TRUE(g.segmentFree({1, 1}, {9, 2}));
  EXPECT_FALSE(g.segmentFree({1, 1}, {11, 1}));  // leaves the grid
  g.set(c, Cell::kFree);
  EXPECT_TRUE(g.segmentFree({1, 5.2}, {9, 5.2}));
  EXPECT_EQ(g.count(Cell::kFree), 1);
  // A diagonal segment that only touches a blocked cell's corner region is caught by the exact traversal.
  GlobalGrid2D h({0, 0}, {4, 4}, 1.0, 0.0);
  h.set({1, 1}, Cell::kOccupied);
  EXPECT_FALSE(h.segmentFree({0.5, 1.9}, {2.5, 1.2}));
  EXPECT_TRUE(h.segmentFree({0.5, 2.1}, {2.5, 2.1}));
}

TEST(Mapping, TheBufferForgetsWhatItLeavesAndOctoMapBringsItBack) {
  const std::vector<Obstacle> world = {box({5, 0, 2}, {1, 1, 4})};
  Perception m = makePerception({}, {-20, -20, 0}, {120, 20, 5});
  SyntheticLidar lidar;
  m.integrate(lidar.scan({0, 0, 1}, world, {}, 1), {});
  ASSERT_EQ(voxelAt(m, {4.45, 0, 1}), Occupancy::kOccupied);
  // Fly 60 m away (scanning nothing of the box) and come back without scanning.
  std::uint64_t seq = 1;
  SyntheticLidar blind = lidar;
  blind.channels = 1;
  blind.elevation_min = blind.elevation_max = M_PI / 2;  // looks straight up: sees nothing
  for (double x = 2; x <= 60; x += 2) m.integrate(blind.scan({x, 0, 1}, {}, {}, ++seq), {});
  EXPECT_EQ(voxelAt(m, {4.45, 0, 1}), Occupancy::kUnknown);              // left the window
  EXPECT_EQ(m.grid().cell(m.grid().cellOf({4.6, 0})), Cell::kOccupied);  // the 2-D grid keeps it
  for (double x = 58; x >= 0; x -= 2) m.integrate(blind.scan({x, 0, 1}, {}, {}, ++seq), {});
  EXPECT_EQ(voxelAt(m, {4.45, 0, 1}), Occupancy::kOccupied);  // re-seeded from OctoMap
}

TEST(Mapping, MemoryStaysBoundedOverAOneKilometreFlight) {
  std::vector<Obstacle> world;
  for (int i = 0; i < 100; ++i) {
    world.push_back(cylinder({10.0 * i + 5, (i % 2 ? 4.0 : -4.0)}, 0.4, 4));
  }
  Perception m = makePerception({}, {-5, -15, 0}, {1010, 15, 5});
  SyntheticLidar lidar;
  lidar.azimuth_count = 180;
  std::size_t local_at_100 = 0, total_at_100 = 0;
  std::uint64_t seq = 0;
  for (double x = 0; x <= 1000; x += 2.0) {
    m.integrate(lidar.scan({x, 0, 1}, world, {}, ++seq), {});
    if (x == 100) {
      local_at_100 = m.local().memoryBytes() + m.field().memoryBytes();
      total_at_100 = m.memoryBytes();
    }
  }
  const std::size_t local_at_1000 = m.local().memoryBytes() + m.field().memoryBytes();
  std::printf("memory: local %.2f MB at 100 m and %.2f MB at 1 km; all maps %.2f MB at 100 m, %.2f MB at 1 km\n",
              local_at_100 / 1e6, local_at_1000 / 1e6, total_at_100 / 1e6, m.memoryBytes() / 1e6);
  EXPECT_LE(local_at_1000, local_at_100 + 64 * 1024);  // the rolling parts do not grow
  EXPECT_LT(m.memoryBytes(), 32u * 1000 * 1000);
  // It mapped what it passed: the last trees are in the grid, the first ones still are.
  EXPECT_EQ(m.grid().cell(m.grid().cellOf({995.0, 4.0 - 0.3})), Cell::kOccupied);
  EXPECT_EQ(m.grid().cell(m.grid().cellOf({5.0, -4.0 + 0.3})), Cell::kOccupied);
}

TEST(Mapping, SavesTheOctreeAndTheGridImage) {
  Perception m = makePerception();
  SyntheticLidar lidar;
  m.integrate(lidar.scan({0, 0, 1}, {box({4, 0, 2}, {1, 1, 4})}), {});
  const std::string stem = ::testing::TempDir() + "/mapping_save_" + std::to_string(::getpid());
  m.save(stem + ".bt", stem + ".png", {{{0, 0}, 0x00ff00}});
  for (const char* ext : {".bt", ".png"}) {
    std::ifstream f(stem + ext, std::ios::binary);
    ASSERT_TRUE(f.good()) << ext;
    std::string head(8, '\0');
    f.read(head.data(), 8);
    EXPECT_EQ(head.substr(0, 4), std::string(ext) == ".png" ? "\x89PNG" : "# Oc") << ext;
    std::filesystem::remove(stem + ext);
  }
  EXPECT_THROW(m.save("/nonexistent-dir/x.bt", "/nonexistent-dir/x.png"), std::runtime_error);
}

}  // namespace
}  // namespace swarm::mapping

namespace swarm::mapping {
namespace {

// The whole pipeline on the world's own lidar (ODE rays) in the default forest: a flight along agent 2's line
// maps every tree near it and nothing that is not a tree.
TEST(Mapping, TheDefaultForestFromTheWorldsLidar) {
  const Scenario sc = loadScenarioFile(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml");
  sim::PhysicsWorld physics(sc);
  sim::Lidar lidar(sc.world.lidar, physics.space());
  Rng rng(3);
  Perception m(sc.planner.mapping, sc.planner.grid_cell, sc.bounds.min, sc.bounds.max, sc.vehicle.radius);
  LidarScanData scan;
  for (double x = 0; x <= 40; x += 0.3) {
    lidar.scan({x, 0.0, 1.05}, Eigen::Quaterniond::Identity(), physics.vehicleGeom(1), rng, scan);
    m.integrate(scan, {});
  }
  const GlobalGrid2D& g = m.grid();
  const double slack = 0.5 * std::sqrt(2.0) * g.cellSize() + m.local().voxel();
  int occupied = 0;
  for (int x = 0; x < g.width(); ++x) {
    for (int y = 0; y < g.height(); ++y) {
      if (g.cell({x, y}) != Cell::kOccupied) continue;
      ++occupied;
      double nearest = 1e9;
      for (const Obstacle& o : sc.obstacles) nearest = std::min(nearest, o.horizontalDistance(g.centerOf({x, y})));
      // The other two vehicles stand on their take-off points (not masked here: no poses in this test).
      for (const AgentSpec& a : sc.agents)
        nearest = std::min(nearest, (g.centerOf({x, y}) - a.start.head<2>()).norm() - 0.6);
      EXPECT_LE(nearest, slack) << "occupied cell at " << g.centerOf({x, y}).transpose() << " is no tree";
    }
  }
  int near_trees = 0;
  for (const Obstacle& o : sc.obstacles) {
    if (std::abs(o.center.y()) - o.radius > 6.0) continue;
    ++near_trees;
    bool mapped = false;
    for (int dx = -3; dx <= 3 && !mapped; ++dx)
      for (int dy = -3; dy <= 3 && !mapped; ++dy) {
        const Eigen::Vector2i c = g.cellOf(o.center.head<2>()) + Eigen::Vector2i(dx, dy);
        mapped = g.cell(c) == Cell::kOccupied && o.horizontalDistance(g.centerOf(c)) <= slack;
      }
    EXPECT_TRUE(mapped) << o.describe();
  }
  EXPECT_GT(near_trees, 10);
  EXPECT_GT(occupied, 3 * near_trees);
  // The line itself is free: the forest generator keeps starts and goals clear, and the front end could fly it
  // where the trees allow; at least its first and last metres are known free.
  EXPECT_EQ(g.cell(g.cellOf({0.5, 0.0})), Cell::kFree);
  EXPECT_EQ(g.cell(g.cellOf({39.5, 0.0})), Cell::kFree);
}

}  // namespace
}  // namespace swarm::mapping
