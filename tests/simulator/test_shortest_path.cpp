// The report's shortest reference path (simulator/report/shortest_path.hpp): exact lengths on shapes with a
// closed form, unreachable and blocked cases, and on random forests a path that is collision-free and never
// longer than a feasible path found independently (a fine grid search, then shortcutting).
#include <gtest/gtest.h>

#include <cmath>
#include <queue>

#include "common/core/random.hpp"
#include "simulator/report/shortest_path.hpp"

namespace swarm::sim {
namespace {

Obstacle cylinder(double x, double y, double r) {
  Obstacle o;
  o.shape = Obstacle::Shape::kCylinder;
  o.center = Eigen::Vector3d(x, y, 2);
  o.radius = r;
  o.height = 4;
  return o;
}

Obstacle box(double x, double y, double sx, double sy, double z = 2, double sz = 4) {
  Obstacle o;
  o.shape = Obstacle::Shape::kBox;
  o.center = Eigen::Vector3d(x, y, z);
  o.size = Eigen::Vector3d(sx, sy, sz);
  return o;
}

Bounds bounds(double lo, double hi) {
  Bounds b;
  b.min = Eigen::Vector3d(lo, lo, 0);
  b.max = Eigen::Vector3d(hi, hi, 5);
  return b;
}

ShortestPathQuery query(Eigen::Vector2d a, Eigen::Vector2d b, double grow) {
  ShortestPathQuery q;
  q.start = a;
  q.goal = b;
  q.z_low = 0.75;
  q.z_high = 1.25;
  q.grow = grow;
  q.inset = 0.25;
  return q;
}

double clearanceOf(const std::vector<Obstacle>& obstacles, const Eigen::Vector2d& p) {
  double d = 1e9;
  for (const Obstacle& o : obstacles) d = std::min(d, o.horizontalDistance(p));
  return d;
}

TEST(ShortestPath, OpenSpaceIsTheStraightLine) {
  const auto p = shortestPath2D({}, bounds(-20, 20), query({0, 0}, {10, 5}, 0.5));
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->length, std::hypot(10.0, 5.0), 1e-12);
  EXPECT_EQ(p->points.size(), 2u);
}

TEST(ShortestPath, AroundOneDiskInClosedForm) {
  const double a = 0.5, grow = 0.5, R = a + grow, d = 5.0;
  const auto p = shortestPath2D({cylinder(5, 0, a)}, bounds(-20, 20), query({0, 0}, {10, 0}, grow));
  ASSERT_TRUE(p);
  const double expected = 2 * std::sqrt(d * d - R * R) + R * (M_PI - 2 * std::acos(R / d));
  EXPECT_NEAR(p->length, expected, 1e-9);
}

TEST(ShortestPath, AroundABoxAlongItsRoundedCorners) {
  // A 2 x 4 box across the line: over the top corner circles (centres (4, 2) and (6, 2), radius g).
  const double g = 0.5;
  const auto p = shortestPath2D({box(5, 0, 2, 4)}, bounds(-20, 20), query({0, 0}, {10, 0}, g));
  ASSERT_TRUE(p);
  const double dist = std::sqrt(20.0), theta = std::atan2(-2.0, -4.0), alpha = std::acos(g / dist);
  const double phi = 2 * M_PI + theta - alpha;  // the tangent point on the corner circle's upper-left side
  const double expected = 2 * (std::sqrt(dist * dist - g * g) + g * (phi - M_PI / 2)) + 2.0;
  EXPECT_NEAR(p->length, expected, 1e-9);
}

TEST(ShortestPath, ObstaclesOutsideTheFlightBandDoNotCount) {
  // A low wall under the flight height and a slab far above it.
  const auto p = shortestPath2D({box(5, 0, 1, 10, 0.2, 0.4), box(5, 0, 1, 10, 4.5, 1.0)}, bounds(-20, 20),
                                query({0, 0}, {10, 0}, 0.5));
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->length, 10.0, 1e-12);
}

TEST(ShortestPath, TakesAGapOnlyWhenTheGrownShapesLeaveOne) {
  // Trunks of radius 0.3 with centres 2 m apart: a gap of 1.4 m between surfaces.
  const std::vector<Obstacle> pair = {cylinder(5, -1, 0.3), cylinder(5, 1, 0.3)};
  const auto wide = shortestPath2D(pair, bounds(-20, 20), query({0, 0}, {10, 0}, 0.5));  // needs 1.0 m
  ASSERT_TRUE(wide);
  EXPECT_NEAR(wide->length, 10.0, 1e-12);
  const auto narrow = shortestPath2D(pair, bounds(-20, 20), query({0, 0}, {10, 0}, 0.8));  // needs 1.6 m
  ASSERT_TRUE(narrow);
  EXPECT_GT(narrow->length, 10.5);
  for (const Eigen::Vector2d& q : narrow->points) EXPECT_GE(clearanceOf(pair, q), 0.8 - 1e-6);
}

TEST(ShortestPath, StaysInsideTheBounds) {
  // A wall across the whole width but for a passage at one end.
  const std::vector<Obstacle> wall = {box(5, -1, 1, 18)};  // y from -10 to 8 within bounds [-10, 10]
  const auto p = shortestPath2D(wall, bounds(-10, 10), query({0, 0}, {9, 0}, 0.25));
  ASSERT_TRUE(p);
  double highest = -1e9;
  for (const Eigen::Vector2d& q : p->points) {
    EXPECT_LE(q.y(), 10.0 - 0.25 + 1e-6);
    highest = std::max(highest, q.y());
  }
  EXPECT_GE(highest, 8.0 + 0.25 - 1e-6);  // through the passage
}

TEST(ShortestPath, RefusesStartsInsideAndGoalsEnclosed) {
  EXPECT_FALSE(shortestPath2D({cylinder(0.3, 0, 0.2)}, bounds(-20, 20), query({0, 0}, {10, 0}, 0.5)));
  std::vector<Obstacle> ring;
  for (int k = 0; k < 12; ++k)
    ring.push_back(cylinder(10 + 2 * std::cos(k * M_PI / 6), 2 * std::sin(k * M_PI / 6), 0.5));
  EXPECT_FALSE(shortestPath2D(ring, bounds(-20, 20), query({0, 0}, {10, 0}, 0.3)));
}

// An independent feasible path: Dijkstra on a fine 8-connected grid of cells whose centres keep the
// clearance, then greedy shortcutting with the same exact clearance test. Its length bounds the optimum.
double gridPathLength(const std::vector<Obstacle>& obstacles, const Eigen::Vector2d& s, const Eigen::Vector2d& g,
                      double lo, double hi, double grow) {
  const double h = 0.05;
  const int n = static_cast<int>((hi - lo) / h) + 1;
  auto at = [&](int i, int j) { return Eigen::Vector2d(lo + i * h, lo + j * h); };
  auto free = [&](const Eigen::Vector2d& p) { return clearanceOf(obstacles, p) >= grow; };
  auto segFree = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const int steps = static_cast<int>(std::ceil((b - a).norm() / 0.005)) + 1;
    for (int k = 0; k <= steps; ++k) {
      if (!free(a + (b - a) * (static_cast<double>(k) / steps))) return false;
    }
    return true;
  };
  auto cellOf = [&](const Eigen::Vector2d& p) {
    return std::make_pair(static_cast<int>(std::lround((p.x() - lo) / h)),
                          static_cast<int>(std::lround((p.y() - lo) / h)));
  };
  std::vector<char> ok(static_cast<std::size_t>(n * n));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) ok[static_cast<std::size_t>(i * n + j)] = free(at(i, j));
  }
  const auto [si, sj] = cellOf(s);
  const auto [gi, gj] = cellOf(g);
  std::vector<double> dist(ok.size(), 1e18);
  std::vector<int> prev(ok.size(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  dist[static_cast<std::size_t>(si * n + sj)] = 0;
  q.push({0, si * n + sj});
  while (!q.empty()) {
    const auto [d, v] = q.top();
    q.pop();
    if (d > dist[static_cast<std::size_t>(v)]) continue;
    if (v == gi * n + gj) break;
    for (int di = -1; di <= 1; ++di) {
      for (int dj = -1; dj <= 1; ++dj) {
        const int i = v / n + di, j = v % n + dj;
        if ((di == 0 && dj == 0) || i < 0 || j < 0 || i >= n || j >= n || !ok[static_cast<std::size_t>(i * n + j)])
          continue;
        const double w = h * std::hypot(di, dj);
        if (d + w < dist[static_cast<std::size_t>(i * n + j)]) {
          dist[static_cast<std::size_t>(i * n + j)] = d + w;
          prev[static_cast<std::size_t>(i * n + j)] = v;
          q.push({d + w, i * n + j});
        }
      }
    }
  }
  std::vector<Eigen::Vector2d> path;
  for (int v = gi * n + gj; v >= 0; v = prev[static_cast<std::size_t>(v)]) path.push_back(at(v / n, v % n));
  std::reverse(path.begin(), path.end());
  path.front() = s;
  path.back() = g;
  double length = 0;
  for (std::size_t i = 0; i + 1 < path.size();) {
    std::size_t j = path.size() - 1;
    while (j > i + 1 && !segFree(path[i], path[j])) --j;
    length += (path[j] - path[i]).norm();
    i = j;
  }
  return length;
}

TEST(ShortestPath, RandomForestsAreCollisionFreeAndNoLongerThanAGridSearch) {
  Rng rng(17);
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<Obstacle> forest;
    const Eigen::Vector2d s(-8, rng.uniform(-4, 4)), g(8, rng.uniform(-4, 4));
    while (forest.size() < 25) {
      const Obstacle o = cylinder(rng.uniform(-6, 6), rng.uniform(-8, 8), rng.uniform(0.25, 0.6));
      if ((o.center.head<2>() - s).norm() > 2 && (o.center.head<2>() - g).norm() > 2) forest.push_back(o);
    }
    if (trial % 2 == 1) forest.push_back(box(0, rng.uniform(-3, 3), 1.0, 3.0));
    const double grow = 0.5;
    const auto p = shortestPath2D(forest, bounds(-10, 10), query(s, g, grow));
    ASSERT_TRUE(p) << "trial " << trial;
    double polyline = 0;
    for (std::size_t i = 0; i + 1 < p->points.size(); ++i) polyline += (p->points[i + 1] - p->points[i]).norm();
    EXPECT_NEAR(polyline, p->length, 0.01 * p->length) << "trial " << trial;  // arcs drawn as chords
    for (std::size_t i = 0; i + 1 < p->points.size(); ++i) {
      for (int k = 0; k <= 20; ++k) {
        const Eigen::Vector2d q = p->points[i] + (p->points[i + 1] - p->points[i]) * (k / 20.0);
        // Chords of arcs cut inside by at most r (1 - cos(step / 2r)) < 5 mm.
        EXPECT_GE(clearanceOf(forest, q), grow - 5e-3) << "trial " << trial;
      }
    }
    const double grid = gridPathLength(forest, s, g, -10, 10, grow);
    EXPECT_LE(p->length, grid + 1e-6) << "trial " << trial;  // the grid search may also miss a shorter way
    EXPECT_GE(p->length, (g - s).norm() - 1e-9);
  }
}

}  // namespace
}  // namespace swarm::sim
