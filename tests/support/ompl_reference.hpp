#pragma once
// OMPL's planners as the front end's outside reference (benchmarks and the results harness only): they plan on
// the same 2-D grid through the same validity interface (mapping::Clearance), so only the planners differ.

#include <Eigen/Core>

#include "agent/front_end/path_geometry.hpp"
#include "agent/mapping/clearance.hpp"

namespace swarm::test {

enum class OmplPlanner { kRrt, kRrtConnect, kRrtStar };

struct OmplResult {
  bool solved = false;     // an exact solution
  double time_ms = 0.0;    // wall time of the solve [ms]
  front_end::Path2D path;  // start to goal, as OMPL returns it (not simplified); empty unless solved
};

// One problem from `start` to `goal` (goal region radius 0.5 m) inside [lo, hi]; range 3 m and goal bias 0.15
// (the front end's step and bias). RRT and RRTConnect stop at their first solution or after `seconds`; RRT*
// always runs for `seconds` (OMPL 1.5's exact-solution stop does not end RRT*'s run). `seed` seeds OMPL's RNG.
OmplResult solveOmpl(const mapping::Clearance& map, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                     const Eigen::Vector2d& start, const Eigen::Vector2d& goal, OmplPlanner planner, double seconds,
                     unsigned seed);

}  // namespace swarm::test
