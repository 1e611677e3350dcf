#pragma once
// Uniform B-splines in the matrix form of the paper's eq. (7) (Qin 2000): on segment i, with
// u = (t - t_i) / dt in [0, 1) and control points p_i .. p_{i+k-1},
//   p(u) = [1, u, u^2, ..., u^(k-1)] * M_k * [p_i, ..., p_{i+k-1}]^T,
// for order k (degree k-1; the paper's quintic spline is k = 6). Used by the agent's back end and
// controller and by every peer that evaluates a shared swarm/trajectory, so all sides agree.

#include <Eigen/Core>

#include <stdexcept>
#include <vector>

namespace swarm {

// The k x k basis matrix M_k of a uniform B-spline of order k (rows: powers of u, columns: control points).
Eigen::MatrixXd bsplineBasisMatrix(int order);

class UniformBSpline {
 public:
  UniformBSpline() = default;
  // Control points (world frame [m]) of a spline of `order` whose first segment starts at `start_time` [s]
  // and whose knots are `knot_interval` [s] apart. Needs at least `order` control points.
  UniformBSpline(std::vector<Eigen::Vector3d> control_points, int order, double start_time, double knot_interval);

  int order() const { return order_; }
  double startTime() const { return start_time_; }
  double knotInterval() const { return dt_; }
  // The defined interval is [startTime(), endTime()].
  double endTime() const { return start_time_ + segments() * dt_; }
  int segments() const { return static_cast<int>(points_.size()) - order_ + 1; }
  const std::vector<Eigen::Vector3d>& controlPoints() const { return points_; }
  bool empty() const { return points_.empty(); }

  // The `derivative`-th time derivative at t (0 = position, 1 = velocity, ...). Outside the defined interval
  // the spline rests where it starts or ends: the position is the boundary's, every derivative is zero.
  Eigen::Vector3d evaluate(double t, int derivative = 0) const;

  // Segment index and local parameter u in [0, 1] for time t (clamped).
  void locate(double t, int& segment, double& u) const;

 private:
  std::vector<Eigen::Vector3d> points_;
  int order_ = 0;
  double start_time_ = 0.0;
  double dt_ = 1.0;
  Eigen::MatrixXd basis_;  // M_k
};

}  // namespace swarm
