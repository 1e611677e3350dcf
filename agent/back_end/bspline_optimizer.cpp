#include "agent/back_end/bspline_optimizer.hpp"

#include <nlopt.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace swarm::back_end {
namespace {

constexpr int kOrder = 6;  // quintic uniform B-spline (paper section 4.2)
// The result's minimum distances are taken on a grid this many times finer than the cost's samples, so a
// trajectory that only clears the obstacle at the cost's samples is not reported as clear.
constexpr int kFineFactor = 4;
// Q_l and Q_c are exponentials of squared quantities: a snap of 10 m/s^4 over a 0 limit would give exp(100).
// Above this exponent the exponential continues along its tangent (C^1, still increasing, never overflows).
constexpr double kMaxExponent = 30.0;
// Length of L-BFGS's first step [m] (see optimize()).
constexpr double kFirstStep = 0.5;

using Row6 = Eigen::Matrix<double, 1, kOrder>;
using Mat6 = Eigen::Matrix<double, kOrder, kOrder>;
// The 6 control points of one segment, row-major: point r is (p[3r], p[3r+1], p[3r+2]).
using Segment = Eigen::Matrix<double, kOrder, 3, Eigen::RowMajor>;

// exp(e) - 1 for e <= kMaxExponent, its tangent beyond; *slope = d/de.
double clampedExpm1(double e, double* slope) {
  if (e <= kMaxExponent) {
    const double x = std::exp(e);
    *slope = x;
    return x - 1.0;
  }
  const double x = std::exp(kMaxExponent);
  *slope = x;
  return x * (1.0 + (e - kMaxExponent)) - 1.0;
}

// [1, u, ..., u^5] differentiated `derivative` times with respect to u.
Row6 powerRow(double u, int derivative) {
  Row6 r = Row6::Zero();
  double power = 1.0;  // u^(p - derivative)
  for (int p = derivative; p < kOrder; ++p) {
    double coef = 1.0;
    for (int q = 0; q < derivative; ++q) coef *= p - q;
    r[p] = coef * power;
    power *= u;
  }
  return r;
}

bool finite(const Eigen::Vector3d& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

// sum_r w[r] p_r: a point (or derivative) of the segment. Written out because at -O2 GCC does not inline
// Eigen's 1x6 * 6x3 product, which made it the hottest call of an evaluation.
inline Eigen::Vector3d weighted(const Row6& w, const Segment& p) {
  const double* q = p.data();
  double x = 0.0, y = 0.0, z = 0.0;
  for (int r = 0; r < kOrder; ++r) {
    x += w[r] * q[3 * r];
    y += w[r] * q[3 * r + 1];
    z += w[r] * q[3 * r + 2];
  }
  return {x, y, z};
}

// g_seg += w^T g: the gradient of a cost with gradient g at that point, with respect to the segment's points.
inline void accumulate(const Row6& w, const Eigen::Vector3d& g, Segment& g_seg) {
  double* q = g_seg.data();
  for (int r = 0; r < kOrder; ++r) {
    q[3 * r] += w[r] * g.x();
    q[3 * r + 1] += w[r] * g.y();
    q[3 * r + 2] += w[r] * g.z();
  }
}

}  // namespace

namespace detail {
struct OptimizerTables {
  Mat6 basis;  // M_6
  int samples = 1;
  // rows[d][j] = d-th u-derivative of [1, u, ..., u^5] * M_6 at u = j / samples, j = 0..samples (j = samples is
  // u = 1, the end of a segment). Time derivatives divide by dt^d.
  std::array<std::vector<Row6>, 5> rows;
  std::vector<Row6> fine_rows;  // positions at u = j / (kFineFactor * samples), j = 0..kFineFactor * samples
  // quad[d - 2] = M^T (integral over u in [0, 1] of D^d[1..u^5]^T D^d[1..u^5]) M for d = 2, 3, 4: the squared
  // d-th u-derivative of one segment per axis is p^T quad p.
  std::array<Mat6, 3> quad;
};
}  // namespace detail

namespace {

// A fast position-only evaluation of an order-6 spline with a known basis matrix (same clamping as
// UniformBSpline::evaluate, which allocates); any other order goes through evaluate().
Eigen::Vector3d peerPosition(const UniformBSpline& s, double t, const Mat6& basis) {
  if (s.order() != kOrder) return s.evaluate(t);
  int seg = 0;
  double u = 0.0;
  s.locate(t, seg, u);
  // [1, u, ..., u^5] * M_6 written out (Eigen's product is not inlined at -O2; see weighted()).
  double power[kOrder];
  power[0] = 1.0;
  for (int k = 1; k < kOrder; ++k) power[k] = power[k - 1] * u;
  const auto& pts = s.controlPoints();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int r = 0; r < kOrder; ++r) {
    double w = 0.0;
    for (int k = 0; k < kOrder; ++k) w += power[k] * basis(k, r);
    p += w * pts[static_cast<std::size_t>(seg + r)];
  }
  return p;
}

// The cost terms for one problem. Everything that does not depend on the decision variables (the peers'
// positions at the sample times, the basis rows scaled by this dt, the Q_q matrix for this dt, the keep-out
// radii) is computed once here, so an evaluation does no allocation and calls no peer spline.
class Evaluator {
 public:
  Evaluator(const detail::OptimizerTables& pre, const config::BackEndParams& params, const OptimizerLimits& limits,
            const OptimizationProblem& problem)
      : pre_(pre), params_(params), limits_(limits), problem_(problem) {
    const UniformBSpline& s = problem.initial;
    n_ = static_cast<int>(s.controlPoints().size());
    segments_ = s.segments();
    m_ = pre.samples;
    dt_ = s.knotInterval();
    // Time derivative d = (1/dt^d) * u-derivative.
    rows_.resize(static_cast<std::size_t>(5 * (m_ + 1)));
    for (int d = 0; d < 5; ++d) {
      const double scale = std::pow(dt_, -d);
      for (int j = 0; j <= m_; ++j) {
        rows_[index(d, j)] = pre.rows[static_cast<std::size_t>(d)][static_cast<std::size_t>(j)] * scale;
      }
    }
    // Q_q: the squared time derivative, integrated over dt * du: dt^(1 - 2d) times the u-integral.
    const double w[3] = {params.acceleration_weight, params.jerk_weight, params.snap_weight};
    quad_.setZero();
    for (int d = 2; d <= 4; ++d) {
      quad_ += w[d - 2] * std::pow(dt_, 1 - 2 * d) * pre.quad[static_cast<std::size_t>(d - 2)];
    }
    const double limit[4] = {limits.v_max, limits.a_max, params.jerk_max, params.snap_max};
    for (int d = 1; d <= 4; ++d) {
      if (limit[d - 1] > 0.0)
        active_limits_[static_cast<std::size_t>(num_limits_++)] = {d, limit[d - 1] * limit[d - 1]};
    }
    for (const PeerTrajectory& peer : problem.peers) {
      if (peer.spline.empty()) continue;  // no shared trajectory: the caller substitutes one (docs/design.md)
      const double keep_out = limits.d_uav + peer.extra_keep_out;
      keep_out2_.push_back(keep_out > 0.0 ? keep_out * keep_out : 0.0);  // 0: never active
      peers_.push_back(&peer);
    }
    // The peers' positions at the sample times do not depend on the decision variables: once per problem.
    if (limits.reciprocal) {
      const std::size_t samples = static_cast<std::size_t>(segments_ * m_ + 1);
      peer_positions_.resize(samples * peers_.size());
      for (std::size_t k = 0; k < samples; ++k) {
        const double t = sampleTime(static_cast<int>(k));
        for (std::size_t j = 0; j < peers_.size(); ++j) {
          peer_positions_[k * peers_.size() + j] = peerPosition(peers_[j]->spline, t, pre.basis);
        }
      }
    }
  }

  int size() const { return n_; }

  // One term at the control points pts[0..n); adds its gradient to grad[0..n) when grad is not null. Only the
  // segments from first_segment on are included (the optimiser skips the ones that hang on fixed points only:
  // their cost is a constant).
  double term(CostTerm which, const Eigen::Vector3d* pts, Eigen::Vector3d* grad, int first_segment) const {
    switch (which) {
      case CostTerm::kEndpoint:
        return endpoint(pts, grad);
      case CostTerm::kObstacle:
        return sampled(pts, grad, first_segment, true, false, false);
      case CostTerm::kReciprocal:
        return sampled(pts, grad, first_segment, false, true, false);
      case CostTerm::kQuadratic:
        return quadratic(pts, grad, first_segment);
      case CostTerm::kLimits:
        return sampled(pts, grad, first_segment, false, false, true);
    }
    return 0.0;
  }

  // Q_s + Q_o + Q_q + Q_l, and Q_c in the proposed mode.
  double total(const Eigen::Vector3d* pts, Eigen::Vector3d* grad, int first_segment) const {
    return endpoint(pts, grad) + quadratic(pts, grad, first_segment) +
           sampled(pts, grad, first_segment, true, limits_.reciprocal, true);
  }

  // Minimum distance to obstacles and to any peer [m] over a grid kFineFactor times finer than the cost's.
  void minDistances(const std::vector<Eigen::Vector3d>& pts, double* obstacle_min, double* peer_min) const {
    *obstacle_min = std::numeric_limits<double>::infinity();
    *peer_min = std::numeric_limits<double>::infinity();
    const int fine = kFineFactor * m_;
    for (int i = 0; i < segments_; ++i) {
      const Segment p_seg = gather(pts.data(), i);
      const int last = i + 1 == segments_ ? fine : fine - 1;
      for (int j = 0; j <= last; ++j) {
        const Eigen::Vector3d p = weighted(pre_.fine_rows[static_cast<std::size_t>(j)], p_seg);
        if (problem_.distance) *obstacle_min = std::min(*obstacle_min, problem_.distance(p, nullptr));
        const double t = problem_.initial.startTime() + (i + static_cast<double>(j) / fine) * dt_;
        for (const PeerTrajectory* peer : peers_) {
          *peer_min = std::min(*peer_min, (p - peerPosition(peer->spline, t, pre_.basis)).norm());
        }
      }
    }
  }

 private:
  std::size_t index(int derivative, int j) const { return static_cast<std::size_t>(derivative * (m_ + 1) + j); }

  // Sample k (k = 0 .. segments * m) is at u = (k mod m) / m of segment k / m; the last one is the spline's end.
  double sampleTime(int k) const { return problem_.initial.startTime() + static_cast<double>(k) / m_ * dt_; }

  Segment gather(const Eigen::Vector3d* pts, int segment) const {
    Segment p;
    for (int r = 0; r < kOrder; ++r) p.row(r) = pts[segment + r].transpose();
    return p;
  }

  // Q_s: w_p |p(T) - p_end|^2 + w_v |v(T) - v_end|^2 at T = endTime() (last segment, u = 1).
  double endpoint(const Eigen::Vector3d* pts, Eigen::Vector3d* grad) const {
    const int i = segments_ - 1;
    const Segment p = gather(pts, i);
    const Row6& w0 = rows_[index(0, m_)];
    const Row6& w1 = rows_[index(1, m_)];
    const Eigen::Vector3d ep = weighted(w0, p) - problem_.end_position;
    const Eigen::Vector3d ev = weighted(w1, p) - problem_.end_velocity;
    const double wp = params_.endpoint_position_weight;
    const double wv = params_.endpoint_velocity_weight;
    if (grad) {
      for (int r = 0; r < kOrder; ++r) grad[i + r] += (2.0 * wp * w0[r]) * ep + (2.0 * wv * w1[r]) * ev;
    }
    return wp * ep.squaredNorm() + wv * ev.squaredNorm();
  }

  // Q_q: sum over segments of p_x^T Q p_x + p_y^T Q p_y + p_z^T Q p_z, the exact integral of
  // a_w |p''|^2 + j_w |p'''|^2 + s_w |p''''|^2 over the spline.
  double quadratic(const Eigen::Vector3d* pts, Eigen::Vector3d* grad, int first_segment) const {
    double f = 0.0;
    for (int i = first_segment; i < segments_; ++i) {
      const Segment p = gather(pts, i);
      const Segment qp = quad_ * p;
      f += p.cwiseProduct(qp).sum();
      if (grad) {
        for (int r = 0; r < kOrder; ++r) grad[i + r] += 2.0 * qp.row(r).transpose();
      }
    }
    return f;
  }

  // The sample-based terms in one pass over the samples of segments first_segment.. (u = j / m, j < m, and
  // the spline's end): each segment's points are gathered once, the position is computed once for Q_o and
  // Q_c, and the gradient is accumulated per segment and scattered once.
  //  Q_o: collision_weight * 0.5 (d - d_th)^2 / d_th where the distance d < d_th (Usenko et al. 2017).
  //  Q_c: eq. (11) in the continuous form lambda_c (exp((D^2 - d^2) / tau) - 1) for d < D (the paper's
  //       integrand alone jumps from 1 to 0 at d = D; docs/algorithm-notes.md), D = d_uav + the peer's
  //       extra keep-out, d the distance to the peer's shared trajectory at the same absolute time. The
  //       integral is the sum over the samples without the dt / m factor, a constant absorbed into lambda_c as
  //       in ewok's Q_o and Q_l.
  //  Q_l: limit_weight (exp(|x|^2 - L^2) - 1) where |x| > L, for velocity, acceleration, jerk and snap (a limit
  //       <= 0 is off). Units mix inside the exponent as in Usenko et al. 2017; the exponent is clamped
  //       (kMaxExponent) so a far-off jerk or snap stays finite.
  double sampled(const Eigen::Vector3d* pts, Eigen::Vector3d* grad, int first_segment, bool obstacle, bool reciprocal,
                 bool soft_limits) const {
    obstacle = obstacle && static_cast<bool>(problem_.distance);
    reciprocal = reciprocal && !peer_positions_.empty();
    soft_limits = soft_limits && num_limits_ > 0;
    if (!obstacle && !reciprocal && !soft_limits) return 0.0;
    const double dth = params_.collision_distance;
    const double w_o = params_.collision_weight;
    const double w_l = params_.limit_weight;
    const double lambda = limits_.lambda_c;
    const double inv_tau = 1.0 / limits_.tau;
    const std::size_t np = peers_.size();
    double f_o = 0.0, f_c = 0.0, f_l = 0.0;
    for (int i = first_segment; i < segments_; ++i) {
      const Segment p_seg = gather(pts, i);
      Segment g_seg = Segment::Zero();  // d cost / d (the segment's points)
      const int last = i + 1 == segments_ ? m_ : m_ - 1;
      for (int j = 0; j <= last; ++j) {
        if (obstacle || reciprocal) {
          const Row6& w0 = rows_[index(0, j)];
          const Eigen::Vector3d p = weighted(w0, p_seg);
          Eigen::Vector3d gp = Eigen::Vector3d::Zero();  // d cost / d p
          if (obstacle) {
            Eigen::Vector3d dgrad = Eigen::Vector3d::Zero();
            const double d = problem_.distance(p, grad ? &dgrad : nullptr);
            // A non-finite distance carries no information: the sample is left out rather than poisoning
            // the sum.
            if (d < dth && std::isfinite(d)) {
              const double diff = d - dth;
              f_o += 0.5 * diff * diff / dth;
              if (finite(dgrad)) gp += (w_o * diff / dth) * dgrad;
            }
          }
          if (reciprocal) {
            const Eigen::Vector3d* q = &peer_positions_[static_cast<std::size_t>(i * m_ + j) * np];
            for (std::size_t k = 0; k < np; ++k) {
              const Eigen::Vector3d diff = p - q[k];
              const double d2 = diff.squaredNorm();
              if (!(d2 < keep_out2_[k])) continue;
              double slope = 0.0;
              f_c += clampedExpm1((keep_out2_[k] - d2) * inv_tau, &slope);
              gp += (-2.0 * lambda * slope * inv_tau) * diff;
            }
          }
          if (grad) accumulate(w0, gp, g_seg);
        }
        if (soft_limits) {
          for (int l = 0; l < num_limits_; ++l) {
            const Limit& lim = active_limits_[static_cast<std::size_t>(l)];
            const Row6& wd = rows_[index(lim.derivative, j)];
            const Eigen::Vector3d x = weighted(wd, p_seg);
            const double e = x.squaredNorm() - lim.limit2;
            if (!(e > 0.0)) continue;
            double slope = 0.0;
            f_l += clampedExpm1(e, &slope);
            if (grad) accumulate(wd, (2.0 * w_l * slope) * x, g_seg);
          }
        }
      }
      if (grad) {
        for (int r = 0; r < kOrder; ++r) grad[i + r] += g_seg.row(r).transpose();
      }
    }
    return w_o * f_o + lambda * f_c + w_l * f_l;
  }

  struct Limit {
    int derivative = 1;
    double limit2 = 0.0;  // squared limit [(m/s^d)^2]
  };

  const detail::OptimizerTables& pre_;
  const config::BackEndParams& params_;
  const OptimizerLimits& limits_;
  const OptimizationProblem& problem_;
  int n_ = 0;
  int segments_ = 0;
  int m_ = 1;
  double dt_ = 1.0;
  std::vector<Row6> rows_;  // [d * (m + 1) + j]: pre.rows[d][j] / dt^d, the time-derivative weights
  Mat6 quad_;               // Q_q's per-segment matrix for this dt and the weights
  std::array<Limit, 4> active_limits_{};
  int num_limits_ = 0;
  std::vector<const PeerTrajectory*> peers_;
  std::vector<double> keep_out2_;                // (d_uav + extra keep-out)^2 per used peer [m^2]
  std::vector<Eigen::Vector3d> peer_positions_;  // [sample * peers + peer], world frame [m]
};

// Why a problem cannot be optimised, or empty.
std::string checkProblem(const OptimizationProblem& problem) {
  const UniformBSpline& s = problem.initial;
  if (s.empty()) return "empty initial spline";
  if (s.order() != kOrder) return "initial spline is not of order 6";
  if (problem.fixed < 0) return "negative number of fixed control points";
  for (const Eigen::Vector3d& p : s.controlPoints()) {
    if (!finite(p)) return "non-finite initial control point";
  }
  if (!finite(problem.end_position) || !finite(problem.end_velocity)) return "non-finite endpoint target";
  return {};
}

void checkPoints(const OptimizationProblem& problem, const std::vector<Eigen::Vector3d>& points) {
  if (problem.initial.order() != kOrder) throw std::invalid_argument("BsplineOptimizer: spline order must be 6");
  if (points.size() != problem.initial.controlPoints().size()) {
    throw std::invalid_argument("BsplineOptimizer: points must have as many entries as the initial spline");
  }
}

struct ObjectiveData {
  const Evaluator* eval = nullptr;
  std::vector<Eigen::Vector3d> points;    // all control points; the free ones are overwritten from x
  std::vector<Eigen::Vector3d> gradient;  // per control point
  int fixed = 0;
  int first_segment = 0;
  int evaluations = 0;
  double scale = 1.0;  // the cost NLopt sees is scale * Q (see optimize())
  double best_f = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
  std::vector<double>* costs = nullptr;  // every evaluation's cost (unscaled), for a plot
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  auto& c = *static_cast<ObjectiveData*>(data);
  ++c.evaluations;
  const int free = static_cast<int>(n / 3);
  for (int k = 0; k < free; ++k)
    c.points[static_cast<std::size_t>(c.fixed + k)] = Eigen::Map<const Eigen::Vector3d>(x + 3 * k);
  if (grad) std::fill(c.gradient.begin(), c.gradient.end(), Eigen::Vector3d::Zero());
  const double f = c.scale * c.eval->total(c.points.data(), grad ? c.gradient.data() : nullptr, c.first_segment);
  if (grad) {
    for (int k = 0; k < free; ++k) {
      const Eigen::Vector3d& g = c.gradient[static_cast<std::size_t>(c.fixed + k)];
      Eigen::Map<Eigen::Vector3d>(grad + 3 * k) = finite(g) ? Eigen::Vector3d(c.scale * g) : Eigen::Vector3d::Zero();
    }
  }
  if (c.costs != nullptr) c.costs->push_back(f / c.scale);
  if (!std::isfinite(f)) return std::numeric_limits<double>::max();  // tells the line search to back off
  if (f < c.best_f) {
    c.best_f = f;
    c.best_x.assign(x, x + n);
  }
  return f;
}

}  // namespace

BsplineOptimizer::BsplineOptimizer(const config::BackEndParams& params, const OptimizerLimits& limits)
    : params_(params), limits_(limits) {
  auto pre = std::make_shared<detail::OptimizerTables>();
  pre->basis = bsplineBasisMatrix(kOrder);
  pre->samples = std::max(1, params.samples_per_segment);
  const int m = pre->samples;
  for (int d = 0; d < 5; ++d) {
    auto& rows = pre->rows[static_cast<std::size_t>(d)];
    rows.resize(static_cast<std::size_t>(m + 1));
    for (int j = 0; j <= m; ++j)
      rows[static_cast<std::size_t>(j)] = powerRow(static_cast<double>(j) / m, d) * pre->basis;
  }
  const int fine = kFineFactor * m;
  pre->fine_rows.resize(static_cast<std::size_t>(fine + 1));
  for (int j = 0; j <= fine; ++j) {
    pre->fine_rows[static_cast<std::size_t>(j)] = powerRow(static_cast<double>(j) / fine, 0) * pre->basis;
  }
  for (int d = 2; d <= 4; ++d) {
    // Gram matrix of the d-th derivatives of the monomials over [0, 1]: c_p c_q / (p + q - 2d + 1).
    Mat6 gram = Mat6::Zero();
    for (int p = d; p < kOrder; ++p) {
      for (int q = d; q < kOrder; ++q) {
        double cp = 1.0, cq = 1.0;
        for (int r = 0; r < d; ++r) {
          cp *= p - r;
          cq *= q - r;
        }
        gram(p, q) = cp * cq / (p + q - 2 * d + 1);
      }
    }
    pre->quad[static_cast<std::size_t>(d - 2)] = pre->basis.transpose() * gram * pre->basis;
  }
  pre_ = std::move(pre);
}

double BsplineOptimizer::term(CostTerm which, const OptimizationProblem& problem,
                              const std::vector<Eigen::Vector3d>& points,
                              std::vector<Eigen::Vector3d>* gradient) const {
  checkPoints(problem, points);
  if (which == CostTerm::kReciprocal && !limits_.reciprocal) {
    if (gradient) gradient->assign(points.size(), Eigen::Vector3d::Zero());
    return 0.0;
  }
  const Evaluator eval(*pre_, params_, limits_, problem);
  if (gradient) gradient->assign(points.size(), Eigen::Vector3d::Zero());
  return eval.term(which, points.data(), gradient ? gradient->data() : nullptr, 0);
}

double BsplineOptimizer::total(const OptimizationProblem& problem, const std::vector<Eigen::Vector3d>& points,
                               std::vector<Eigen::Vector3d>* gradient) const {
  checkPoints(problem, points);
  const Evaluator eval(*pre_, params_, limits_, problem);
  if (gradient) gradient->assign(points.size(), Eigen::Vector3d::Zero());
  return eval.total(points.data(), gradient ? gradient->data() : nullptr, 0);
}

OptimizationResult BsplineOptimizer::optimize(const OptimizationProblem& problem) const {
  const auto start = std::chrono::steady_clock::now();
  OptimizationResult result;
  result.spline = problem.initial;
  result.initial = problem.initial;
  result.min_obstacle_distance = std::numeric_limits<double>::infinity();
  result.min_peer_distance = std::numeric_limits<double>::infinity();
  const auto finish = [&](OptimizationResult& r) -> OptimizationResult& {
    r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return r;
  };

  if (const std::string why = checkProblem(problem); !why.empty()) {
    result.nlopt_result = nlopt::INVALID_ARGS;
    result.message = "invalid problem: " + why;
    return finish(result);
  }

  const UniformBSpline& initial = problem.initial;
  const Evaluator eval(*pre_, params_, limits_, problem);
  const int n = eval.size();
  const int fixed = std::min(problem.fixed, n);
  const int free = n - fixed;

  ObjectiveData data;
  data.eval = &eval;
  data.points = initial.controlPoints();
  data.gradient.assign(data.points.size(), Eigen::Vector3d::Zero());
  data.fixed = fixed;
  data.costs = &result.evaluation_costs;
  // Segment i hangs on points i..i+5: the ones before fixed - 5 are constant and left out of the search.
  data.first_segment = std::max(0, fixed - (kOrder - 1));
  result.initial_cost = eval.total(data.points.data(), nullptr, 0);
  result.cost = result.initial_cost;
  if (free > 0 && solver_ == Solver::kLbfgs) {
    // NLopt's L-BFGS (Luksan's PLIS) starts with a unit step along -grad: with Q_o's weight 1e5 that is a
    // jump of 1e5 m, and its line search gives up (NLOPT_FAILURE) before it has shrunk back to the metre
    // scale. Scaling the cost so that the first step is kFirstStep long leaves the minimiser unchanged and
    // fixes that; from the second iteration on L-BFGS takes its scale from the curvature.
    eval.total(data.points.data(), data.gradient.data(), data.first_segment);
    double g2 = 0.0;
    for (int k = fixed; k < n; ++k) g2 += data.gradient[static_cast<std::size_t>(k)].squaredNorm();
    if (std::isfinite(g2) && std::sqrt(g2) > kFirstStep) data.scale = kFirstStep / std::sqrt(g2);
  }
  if (free > 0) {
    const unsigned dim = static_cast<unsigned>(3 * free);
    std::vector<double> x(dim);
    for (int k = 0; k < free; ++k) {
      Eigen::Map<Eigen::Vector3d>(x.data() + 3 * k) = data.points[static_cast<std::size_t>(fixed + k)];
    }
    // L-BFGS by default: on bench_back_end (forest, two peers, 7 segments, 100 evaluations) it leaves 80 %
    // of the results clear of the trunks against MMA's 73 % and more of them apart from the peers, for a
    // median time within the 1 ms target; MMA (ewok's choice) is ~20 % faster per run and selectable with
    // setSolver.
    nlopt::opt opt(solver_ == Solver::kMma ? nlopt::LD_MMA : nlopt::LD_LBFGS, dim);
    opt.set_min_objective(objective, &data);
    opt.set_maxeval(params_.max_iterations);
    opt.set_maxtime(params_.max_time_ms * 1e-3);
    opt.set_xtol_rel(params_.xtol_rel);
    // L-BFGS's memory: NLopt's default here is max_iterations pairs, whose bookkeeping (Luksan's
    // O(memory x variables) products per iteration) took a fifth of the time; 20 gives the same results on
    // bench_back_end about 15 % faster.
    if (solver_ == Solver::kLbfgs) opt.set_vector_storage(20);
    double f = 0.0;
    try {
      result.nlopt_result = static_cast<int>(opt.optimize(x, f));
      result.message = nlopt_result_to_string(static_cast<nlopt_result>(result.nlopt_result));
    } catch (const nlopt::roundoff_limited&) {
      // Common for L-BFGS near a minimum of a cost with kinks (the thresholds of Q_o, Q_c, Q_l): the best
      // point found is as good as the solver gets.
      result.nlopt_result = nlopt::ROUNDOFF_LIMITED;
      result.message = "roundoff limited, kept the best point";
    } catch (const std::exception& e) {
      result.nlopt_result = static_cast<int>(opt.last_optimize_result());
      result.message = std::string("nlopt: ") + e.what() + ", kept the best point";
    }
    result.evaluations = data.evaluations;
    if (data.best_x.size() == dim) {
      std::vector<Eigen::Vector3d> points = initial.controlPoints();
      bool ok = true;
      for (int k = 0; k < free; ++k) {
        const Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3d>(data.best_x.data() + 3 * k);
        ok = ok && finite(p);
        points[static_cast<std::size_t>(fixed + k)] = p;
      }
      if (ok) {
        result.cost = eval.total(points.data(), nullptr, 0);
        result.spline = UniformBSpline(std::move(points), initial.order(), initial.startTime(), initial.knotInterval());
      } else {
        result.message += "; non-finite result, returned the initial spline";
      }
    } else {
      result.message += "; no finite cost evaluated, returned the initial spline";
    }
  } else {
    result.message = "no free control points";
  }
  eval.minDistances(result.spline.controlPoints(), &result.min_obstacle_distance, &result.min_peer_distance);
  finish(result);
  for (CostTerm t : {CostTerm::kEndpoint, CostTerm::kObstacle, CostTerm::kReciprocal, CostTerm::kQuadratic,
                     CostTerm::kLimits}) {
    if (t != CostTerm::kReciprocal || limits_.reciprocal) {
      result.terms[static_cast<std::size_t>(t)] = eval.term(t, result.spline.controlPoints().data(), nullptr, 0);
    }
  }
  return result;
}

}  // namespace swarm::back_end
