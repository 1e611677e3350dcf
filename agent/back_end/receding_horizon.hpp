#pragma once
// The back end's receding horizon (paper section 4.2, Fig. 5; docs/algorithm-notes.md). The vehicle
// flies one quintic uniform B-spline (knot spacing dt, absolute sim time). At each replan (2 Hz):
//   1. the segment being flown now is kept exactly: its six control points are copied and held, so position,
//      velocity, acceleration, jerk and snap stay continuous across the replan (the execution horizon);
//   2. a min-snap polynomial (order 9) is laid from the state where that segment ends, through the rest of the
//      front end's guidance path, with times from v_max / a_max;
//   3. the next `horizon_segments - 1` segments' control points are sampled from the polynomial and optimised
//      (BsplineOptimizer: smoothness, obstacles, peers' trajectories, derivatives, limits) — the planning
//      horizon;
//   4. the result is checked: it must keep `safe_clearance` from obstacles, the required separation from
//      every peer's trajectory (requiredSeparation: d_uav, the tracking allowance, the peer's uncertainty and
//      staleness), stay under 1.3 v_max, and be able to stop in space seen free; otherwise it is refused (the
//      caller brakes to a hover and this class restarts from the vehicle's measured state at the next replan).
// Unknown space is never a hazard (FASTER's idea, Tordesillas et al. 2019): the guidance ends before the first
// point the lidar has not seen free, so the polynomial comes to rest short of it, and a trajectory is refused
// unless braking (at a_max, along the motion) from any moment until the next replan can take effect ends in
// space seen free. A refusal brakes, which the previous check has made safe.
// No DDS, no map classes (the distance field and the seen-free test come in as functions).

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

#include "agent/back_end/bspline_optimizer.hpp"
#include "agent/back_end/min_snap.hpp"
#include "common/config/planner_params.hpp"
#include "common/math/bspline.hpp"

namespace swarm::back_end {

struct HorizonInput {
  double time = 0.0;                                  // sim time now [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero(); // measured (used to start over and to check tracking)
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> guidance;              // the front end's path, last = where to stop [m];
                                                      // fewer than 2 points: brake along the motion
  DistanceFunction distance;                          // may be empty (no obstacles known)
  std::function<bool(const Eigen::Vector3d&)> known_free;  // seen free by the lidar; empty: all space is known
  std::vector<PeerTrajectory> peers;
};

struct HorizonResult {
  bool safe = false;                  // the new trajectory passed the checks and replaced the old one
  OptimizationResult optimization;
  PiecewisePolynomial polynomial;     // the min-snap guidance of this replan
  double polynomial_ms = 0.0;         // wall time of the min-snap solve
  std::string detail;                 // why it was refused, or a summary
};

class RecedingHorizon {
 public:
  explicit RecedingHorizon(const config::PlannerParams& params);

  // Start over from the measured state at `time`: a spline that starts there with that velocity.
  void reset(double time, const Eigen::Vector3d& position, const Eigen::Vector3d& velocity);
  HorizonResult replan(const HorizonInput& in);

  bool hasTrajectory() const { return !trajectory_.empty(); }
  const UniformBSpline& trajectory() const { return trajectory_; }

 private:
  // Why an optimised trajectory must not be flown ("" when it may): replan's step 4.
  std::string refusal(const OptimizationResult& o, const HorizonInput& in, double start, double t_c,
                      double speed) const;
  config::PlannerParams params_;
  BsplineOptimizer optimizer_;
  UniformBSpline trajectory_;
};

// The keep-out a peer's shared trajectory gets beyond d_uav: peer_margin and its position uncertainty, plus, once the peer
// has been silent (no pose) for longer than `peer_timeout`, `stale_growth` per further second, up to 3 m
// (docs/design.md: a silent peer stays an obstacle, growing with the time since it was last heard).
double peerKeepOut(const config::BackEndParams& params, double position_sigma, double age);

// The closest a peer's trajectory may come to ours (vehicle centres) in the check of every new trajectory:
// d_uav plus separation_margin, plus what the peer's keep-out holds beyond Q_c's aiming margin (its position
// uncertainty and staleness) [m].
double requiredSeparation(const config::PlannerParams& params, const PeerTrajectory& peer);

// The closest approach of `own` to the peer's trajectory over [from, to] (sampled every 0.05 s) [m].
double closestApproach(const UniformBSpline& own, const PeerTrajectory& peer, double from, double to);

// A quintic spline holding still at p from `time` on (knot spacing dt): a hover, or a peer known only by
// its position.
UniformBSpline hoverSpline(const Eigen::Vector3d& p, double time, double dt);

}  // namespace swarm::back_end
