#pragma once
// Minimum-snap piecewise polynomial of order 9 (degree 9, 10 coefficients per segment and axis) through a
// polyline, in closed form after Richter, Bry and Roy 2016: each segment's coefficients are mapped to the
// derivatives 0..4 at its two ends (mapping matrix A), the derivatives are split by a selection matrix C into
// fixed ones (waypoint positions, the start's velocity and acceleration, the end at rest) and free ones
// (everything else, shared between neighbouring segments so the curve is continuous up to snap), and the
// free ones come from the unconstrained QP  d_P* = -R_PP^-1 R_FP^T d_F  with R = C A^-T Q A^-1 C^T.
// The paper's section 4.2, eqs. (3)-(6) (eq. 4 is garbled in the text; see docs/algorithm-notes.md).
// No DDS, no maps: plain Eigen.

#include <Eigen/Core>

#include <vector>

namespace swarm::back_end {

// The state the polynomial starts from (position = first waypoint). Jerk and snap at the start are free.
struct StartState {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // [m/s^2]
};

class PiecewisePolynomial {
 public:
  static constexpr int kOrder = 10;  // coefficients per segment and axis (degree 9)

  PiecewisePolynomial() = default;
  // coefficients[i] is 10 x 3: row j = coefficient of tau^j (tau = t - segment start, seconds), column = axis.
  // Throws std::invalid_argument unless there is one finite duration > 0 [s] per coefficient block, all finite.
  PiecewisePolynomial(double start_time, std::vector<double> durations,
                      std::vector<Eigen::Matrix<double, 10, 3>> coefficients);

  double startTime() const { return start_time_; }
  double endTime() const;
  int segments() const { return static_cast<int>(durations_.size()); }
  const std::vector<double>& durations() const { return durations_; }
  const std::vector<Eigen::Matrix<double, 10, 3>>& coefficients() const { return coefficients_; }
  bool empty() const { return durations_.empty(); }

  // The derivative-th time derivative at absolute time t. Before the start / after the end it rests at the
  // boundary position (derivatives zero), like UniformBSpline. At an interior knot the later segment is used.
  // Throws std::invalid_argument for a negative derivative.
  Eigen::Vector3d evaluate(double t, int derivative = 0) const;
  // The integral of the squared snap over the whole curve, summed over the axes (the QP's cost).
  double snapCost() const;
  // Sampled maxima of |velocity| and |acceleration| (for checks and time scaling).
  double maxSpeed(int samples_per_segment = 20) const;
  double maxAcceleration(int samples_per_segment = 20) const;
  // Sampled maximum of |derivative| over one segment.
  double segmentMax(int segment, int derivative, int samples_per_segment = 20) const;

 private:
  double start_time_ = 0.0;
  std::vector<double> durations_;
  std::vector<Eigen::Matrix<double, 10, 3>> coefficients_;
  std::vector<double> segment_starts_;  // absolute start time of each segment [s]
};

// Segment durations [s] from v_max [m/s] and a_max [m/s^2]: one trapezoidal speed profile along the whole
// polyline's arc length (from `start_speed` [m/s], clamped to v_max, up at a_max to v_max, cruise, brake at a_max
// to rest at the last waypoint; a triangle if v_max is not reached, harder braking if the start is too fast to
// stop in time), and each segment gets the time the profile spends on it. Corners are not slowed for; that is
// minSnapWithinLimits' stretching. Never below `min_duration` [s]. Throws std::invalid_argument on bad input.
std::vector<double> allocateTimes(const std::vector<Eigen::Vector3d>& waypoints, double v_max, double a_max,
                                  double start_speed = 0.0, double min_duration = 0.1);

// The min-snap polynomial through `waypoints` (>= 2, no two consecutive equal) with the given durations,
// starting at `start_time` in `start` and ending at rest (velocity, acceleration, jerk, snap zero).
// Throws std::invalid_argument on bad input.
PiecewisePolynomial minSnap(const std::vector<Eigen::Vector3d>& waypoints, const std::vector<double>& durations,
                            const StartState& start, double start_time);

// allocateTimes + minSnap, then stretches durations until the sampled speed and acceleration are within
// v_max and a_max (2 % tolerance): the first rounds scale only the segments over a limit, each by its
// max(v ratio, sqrt(a ratio), 1.02); later rounds scale all of them by the worst ratio; at most 12 solves,
// the last one is returned even if still over. Times only grow. A start state
// already beyond a limit raises that limit to the start's own value (stretching cannot change it). What the back
// end calls. Throws std::invalid_argument on bad input.
PiecewisePolynomial minSnapWithinLimits(const std::vector<Eigen::Vector3d>& waypoints, const StartState& start,
                                        double start_time, double v_max, double a_max);

}  // namespace swarm::back_end
