#include "common/math/bspline.hpp"

#include <algorithm>
#include <cmath>

namespace swarm {
namespace {

double binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

double factorial(int n) {
  double r = 1.0;
  for (int i = 2; i <= n; ++i) r *= i;
  return r;
}

}  // namespace

Eigen::MatrixXd bsplineBasisMatrix(int k) {
  // m_ij = C(k-1, i) / (k-1)! * sum_{s=j}^{k-1} (-1)^(s-j) C(k, s-j) (k-s-1)^(k-1-i)   (Qin 2000, eq. 8)
  Eigen::MatrixXd m(k, k);
  for (int i = 0; i < k; ++i) {
    for (int j = 0; j < k; ++j) {
      double sum = 0.0;
      for (int s = j; s < k; ++s) {
        sum += ((s - j) % 2 ? -1.0 : 1.0) * binomial(k, s - j) * std::pow(k - s - 1, k - 1 - i);
      }
      m(i, j) = binomial(k - 1, i) / factorial(k - 1) * sum;
    }
  }
  return m;
}

UniformBSpline::UniformBSpline(std::vector<Eigen::Vector3d> control_points, int order, double start_time,
                               double knot_interval)
    : points_(std::move(control_points)), order_(order), start_time_(start_time), dt_(knot_interval) {
  if (order < 2) throw std::invalid_argument("UniformBSpline: order must be >= 2");
  if (static_cast<int>(points_.size()) < order) {
    throw std::invalid_argument("UniformBSpline: needs at least `order` control points");
  }
  if (!(knot_interval > 0.0) || !std::isfinite(knot_interval) || !std::isfinite(start_time)) {
    throw std::invalid_argument("UniformBSpline: knot interval must be finite and > 0, start time finite");
  }
  basis_ = bsplineBasisMatrix(order);
}

void UniformBSpline::locate(double t, int& segment, double& u) const {
  const double s = (t - start_time_) / dt_;
  if (s <= 0.0) {
    segment = 0;
    u = 0.0;
  } else if (s >= segments()) {
    segment = segments() - 1;
    u = 1.0;
  } else {
    segment = std::min(static_cast<int>(std::floor(s)), segments() - 1);
    u = s - segment;
  }
}

Eigen::Vector3d UniformBSpline::evaluate(double t, int derivative) const {
  if (points_.empty()) return Eigen::Vector3d::Zero();
  if (derivative > 0 && (t < start_time_ || t > endTime())) return Eigen::Vector3d::Zero();
  int segment = 0;
  double u = 0.0;
  locate(t, segment, u);
  // d^n/du^n of [1, u, ..., u^(k-1)], then chain rule: d/dt = (1/dt) d/du.
  Eigen::RowVectorXd powers = Eigen::RowVectorXd::Zero(order_);
  for (int p = derivative; p < order_; ++p) {
    double coef = 1.0;
    for (int q = 0; q < derivative; ++q) coef *= (p - q);
    powers[p] = coef * std::pow(u, p - derivative);
  }
  const Eigen::RowVectorXd weights = powers * basis_;
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int j = 0; j < order_; ++j) out += weights[j] * points_[static_cast<std::size_t>(segment + j)];
  return out / std::pow(dt_, derivative);
}

}  // namespace swarm
