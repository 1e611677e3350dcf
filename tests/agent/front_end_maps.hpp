#pragma once
// Known 2-D maps for the front-end tests and benchmarks: a GlobalGrid2D with the cells under obstacles set
// occupied (as the perception's projection would, without the lidar), and a paper-like random forest.

#include <memory>
#include <vector>

#include "agent/mapping/clearance.hpp"
#include "common/config/mapping_params.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::test {

struct KnownMap {
  mapping::GlobalGrid2D grid;
  mapping::DistanceField field;
  mapping::Clearance clearance;
  std::vector<Obstacle> obstacles;

  KnownMap(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double cell, double inflation,
           std::vector<Obstacle> obs)
      : grid(min, max, cell, inflation), field(config::MappingParams{}, 0.0), clearance(grid, field),
        obstacles(std::move(obs)) {
    for (int x = 0; x < grid.width(); ++x) {
      for (int y = 0; y < grid.height(); ++y) {
        const Eigen::Vector2d c = grid.centerOf({x, y});
        for (const Obstacle& o : obstacles) {
          if (o.horizontalDistance(c) < 0.5 * std::sqrt(2.0) * cell) grid.set({x, y}, mapping::Cell::kOccupied);
        }
      }
    }
  }
  KnownMap(const KnownMap&) = delete;

  // Whether the goal's cell can be reached from the start's through 4-connected unblocked cells (the grid's
  // own notion of a path, so a planner that misses it has failed).
  bool reachable(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const {
    std::vector<char> seen(static_cast<std::size_t>(grid.width()) * grid.height(), 0);
    std::vector<Eigen::Vector2i> open = {grid.cellOf(from)};
    const Eigen::Vector2i goal = grid.cellOf(to);
    if (grid.blocked(open[0]) || grid.blocked(goal)) return false;
    seen[static_cast<std::size_t>(open[0].y()) * grid.width() + open[0].x()] = 1;
    while (!open.empty()) {
      const Eigen::Vector2i c = open.back();
      open.pop_back();
      if (c == goal) return true;
      for (const Eigen::Vector2i& o : {Eigen::Vector2i(1, 0), Eigen::Vector2i(-1, 0), Eigen::Vector2i(0, 1), Eigen::Vector2i(0, -1)}) {
        const Eigen::Vector2i n = c + o;
        if (grid.blocked(n)) continue;
        char& s = seen[static_cast<std::size_t>(n.y()) * grid.width() + n.x()];
        if (s == 0) {
          s = 1;
          open.push_back(n);
        }
      }
    }
    return false;
  }
};

// About the paper's map (section 5.3): 44 x 24 m, `trees` random trunks, starts and goals kept clear.
inline std::unique_ptr<KnownMap> paperForest(std::uint64_t seed, int trees, double cell = 1.0, double inflation = 0.5) {
  ForestSpec f;
  f.count = trees;
  f.min = {4, -10};
  f.max = {38, 10};
  Bounds b;
  b.min = {-2, -12, 0};
  b.max = {42, 12, 5};
  std::vector<AgentSpec> agents(1);
  agents[0].start = {0, 0, 1};
  agents[0].goal = {40, 0, 1};
  return std::make_unique<KnownMap>(Eigen::Vector2d(-2, -12), Eigen::Vector2d(42, 12), cell, inflation,
                                    generateForest(f, seed, b, agents, "test"));
}

}  // namespace swarm::test
