#pragma once
// The back end's optimisation (paper section 4.2, eqs. 7-11): a quintic uniform B-spline (order k = 6) whose
// first `fixed` control points are held (they shape the slice already committed to the controller) and whose
// other control points minimise
//   Q = Q_s + Q_o + Q_c + Q_q + Q_l
// with NLopt and analytic gradients:
//   Q_s  endpoint term: position and velocity at the end of the horizon against the min-snap polynomial's
//        there (Usenko et al. 2017 / ewok's reading of the paper's smoothness term);
//   Q_o  obstacle term: at sample points, 0.5 (d - d_th)^2 / d_th where the distance-field distance d < d_th;
//   Q_c  reciprocal term, eq. (11), against each peer's shared trajectory at the same absolute time, in the
//        continuous form  lambda_c * (exp((d_UAV'^2 - d^2) / tau) - 1)  for d < d_UAV' (d_UAV' = d_uav plus the
//        peer's extra keep-out); absent in the `usenko` mode;
//   Q_q  integral of squared acceleration, jerk and snap (a constant quadratic form in the control points);
//   Q_l  soft limits: exp(|x|^2 - limit^2) - 1 where |x| > limit, for velocity, acceleration, jerk, snap.
// No DDS and no map classes: the distance field comes in as a function.

#include <Eigen/Core>
#include <array>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/config/back_end_params.hpp"
#include "common/math/bspline.hpp"

namespace swarm::back_end {

namespace detail {
struct OptimizerTables;  // basis rows at the sample parameters and the Q_q matrices (built once, dt-free)
}  // namespace detail

// Signed distance [m] from p to the nearest obstacle and its gradient (may be null). Saturates far away.
using DistanceFunction = std::function<double(const Eigen::Vector3d& p, Eigen::Vector3d* gradient)>;

// A peer's shared trajectory, evaluated at absolute time (before its start / after its end it rests at its
// boundary position, see UniformBSpline).
struct PeerTrajectory {
  std::uint32_t id = 0;
  UniformBSpline spline;
  double extra_keep_out = 0.0;  // added to d_uav for this peer (uncertainty, staleness) [m]
};

struct OptimizerLimits {
  double v_max = 1.5;     // [m/s]
  double a_max = 3.0;     // [m/s^2]
  double d_uav = 1.0;     // [m]
  double tau = 0.5;       // [m^2]
  double lambda_c = 1000.0;
  bool reciprocal = true; // false: the `usenko` mode (no Q_c)
};

struct OptimizationProblem {
  UniformBSpline initial;                 // order 6; its control points are the start of the search
  int fixed = 6;                          // the first `fixed` control points are held
  Eigen::Vector3d end_position = Eigen::Vector3d::Zero();  // Q_s targets at initial.endTime()
  Eigen::Vector3d end_velocity = Eigen::Vector3d::Zero();
  DistanceFunction distance;              // may be empty: no obstacle term
  std::vector<PeerTrajectory> peers;
};

// The NLopt algorithm optimize() uses. L-BFGS is the default (faster than MMA here, see the .cpp); MMA is what
// ewok (Usenko et al.'s implementation) uses, kept for comparison in bench_back_end.
enum class Solver { kLbfgs, kMma };

enum class CostTerm { kEndpoint, kObstacle, kReciprocal, kQuadratic, kLimits };

struct OptimizationResult {
  UniformBSpline spline;
  double cost = 0.0;
  double initial_cost = 0.0;
  int evaluations = 0;
  int nlopt_result = 0;                   // nlopt::result
  double time_ms = 0.0;                   // wall time of the optimisation
  double min_obstacle_distance = 0.0;     // over the result, from `distance` [m] (inf without it)
  double min_peer_distance = 0.0;         // over the result, to any peer [m] (inf without peers)
  // (both on a grid 4x finer than the cost's samples)
  std::array<double, 5> terms{};          // the cost of each term at the result, weighted, in CostTerm order
                                          // (Q_c is 0 without the reciprocal term; not in time_ms)
  std::string message;                    // why it stopped, or what went wrong
  UniformBSpline initial;                 // where the search started
  std::vector<double> evaluation_costs;   // the cost at every evaluation NLopt asked for, in order
};

class BsplineOptimizer {
 public:
  BsplineOptimizer(const config::BackEndParams& params, const OptimizerLimits& limits);

  OptimizationResult optimize(const OptimizationProblem& problem) const;

  // One term's cost at the control points `points` (all of them, fixed ones included); its gradient with
  // respect to every control point into *gradient (same size as points; fixed ones get their gradient too).
  double term(CostTerm which, const OptimizationProblem& problem, const std::vector<Eigen::Vector3d>& points,
              std::vector<Eigen::Vector3d>* gradient) const;
  // The sum of all terms the mode uses.
  double total(const OptimizationProblem& problem, const std::vector<Eigen::Vector3d>& points,
               std::vector<Eigen::Vector3d>* gradient) const;

  const config::BackEndParams& params() const { return params_; }
  const OptimizerLimits& limits() const { return limits_; }
  void setSolver(Solver solver) { solver_ = solver; }
  Solver solver() const { return solver_; }

 private:
  config::BackEndParams params_;
  OptimizerLimits limits_;
  std::shared_ptr<const detail::OptimizerTables> pre_;
  Solver solver_ = Solver::kLbfgs;
};

}  // namespace swarm::back_end
