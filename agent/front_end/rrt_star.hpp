#pragma once
// RRT* (Karaman & Frazzoli 2011) on the 2-D global grid, through the shared validity interface
// (mapping::Clearance; unknown space counts as free): seeded sampler with goal bias, nanoflann k-d tree for
// nearest and near neighbours, choose-parent and rewiring with the shrinking radius min(gamma sqrt(log n / n),
// rewire_radius), and greedy path shortening. The plain RRT it grew from (LaValle 1998; Variant::kRrt, the paper's
// Fig. 7 baseline) only extends the nearest node towards each sample and returns the tree's path to the first
// connection with the goal, unshortened. An edge is valid when the inflated grid is free along it and it
// crosses none of the request's forbidden segments (the priority rules' higher-priority path pieces).
// Budgets: an iteration count (deterministic: the same seed and map give the same path) and a wall-clock
// deadline (a safety net; a search that hits it reports kTimedOut).

#include <Eigen/Core>

#include <chrono>
#include <cstdint>
#include <vector>

#include "agent/front_end/path_geometry.hpp"
#include "agent/mapping/clearance.hpp"
#include "common/config/front_end_params.hpp"
#include "common/core/random.hpp"

namespace swarm::front_end {

enum class PlanStatus { kSolved, kTimedOut, kStartBlocked, kGoalBlocked };
const char* statusName(PlanStatus s);

struct PlanRequest {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  std::vector<Segment> forbidden;    // no edge may cross these
  double forbidden_clearance = 0.0;  // ... or come closer to them than this [m]
  double forbidden_exempt = 0.0;     // ... except within this distance of the start: a vehicle that stands on
                                     // or beside a forbidden path must be able to leave it [m]
  const Path2D* hint = nullptr;      // e.g. the previous path: its points are sampled first
  double budget_ms = 50.0;           // wall-clock budget [ms]
};

struct PlanResult {
  PlanStatus status = PlanStatus::kTimedOut;
  Path2D path;                       // start first, goal last, shortened; empty unless kSolved
  int iterations = 0;
  int nodes = 0;
  double tree_length = 0.0;          // the tree's path before shortening [m]
  bool escaped = false;              // the start was inside the inflation: the path's first edge leads out
  double time_ms = 0.0;
  // The search tree, when RrtStar::keepTree is on (for a plot of one tick: swarm-agent --dump-tick): every
  // node and its parent's index (-1 for the root).
  std::vector<Eigen::Vector2d> tree_nodes;
  std::vector<int> tree_parents;
};

class RrtStar {
 public:
  enum class Variant { kRrtStar, kRrt };
  RrtStar(const config::RrtParams& params, std::uint64_t seed, Variant variant = Variant::kRrtStar);

  PlanResult plan(const mapping::Clearance& map, const PlanRequest& request);
  // Keep each search's tree in its result (costs a copy of the tree per search; off by default).
  void keepTree(bool on) { keep_tree_ = on; }

  // True when the edge is free on the map and crosses no forbidden segment.
  static bool edgeValid(const mapping::Clearance& map, const PlanRequest& request, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b);
  // Greedy shortcutting: from each kept point, jump to the farthest later point with a valid edge.
  static Path2D shorten(const mapping::Clearance& map, const PlanRequest& request, const Path2D& path);

 private:
  config::RrtParams params_;
  Rng rng_;
  Variant variant_;
  bool keep_tree_ = false;
};

}  // namespace swarm::front_end
