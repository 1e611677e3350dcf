// The back end's B-spline optimisation (agent/back_end/bspline_optimizer.hpp, paper section 4.2): every cost
// term's gradient against central finite differences, Q_q against a numerical integral, the fixed control
// points held, bad inputs refused or survived, the velocity limit kept, the clearance of Fig. 4 gained and
// the head-on encounter of Fig. 8 resolved by Q_c (and not without it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "agent/back_end/bspline_optimizer.hpp"
#include "common/core/random.hpp"

namespace swarm::back_end {
namespace {

constexpr int kOrder = 6;
constexpr double kDt = 0.5;  // knot interval [s], the planner's default

// Control points of a uniform order-6 spline that follows the line a + v t exactly for t in
// [t0, t0 + (n - 5) dt]: the spline at knot t0 + i dt is the weighted mean of P_i..P_{i+4} centred on P_{i+2}.
std::vector<Eigen::Vector3d> linePoints(const Eigen::Vector3d& a, const Eigen::Vector3d& v, double t0, double dt,
                                        int n) {
  std::vector<Eigen::Vector3d> pts;
  for (int j = 0; j < n; ++j) pts.push_back(a + v * (t0 + (j - 2) * dt));
  return pts;
}

UniformBSpline lineSpline(const Eigen::Vector3d& a, const Eigen::Vector3d& v, double t0, double dt, int n) {
  return UniformBSpline(linePoints(a, v, t0, dt, n), kOrder, t0, dt);
}

struct Cylinder {
  double x, y, radius;  // vertical axis through (x, y), radius [m]
};

// Signed distance to a set of vertical cylinders and the floor z = 0 (the minimum), with its analytic gradient.
DistanceFunction forest(std::vector<Cylinder> cylinders) {
  return [cylinders](const Eigen::Vector3d& p, Eigen::Vector3d* grad) {
    double best = p.z();
    Eigen::Vector3d g(0, 0, 1);
    for (const Cylinder& c : cylinders) {
      const Eigen::Vector2d r(p.x() - c.x, p.y() - c.y);
      const double rho = r.norm();
      const double d = rho - c.radius;
      if (d < best && rho > 1e-12) {
        best = d;
        g = Eigen::Vector3d(r.x() / rho, r.y() / rho, 0);
      }
    }
    if (grad) *grad = g;
    return best;
  };
}

// Maximum speed [m/s] of s over [from, s.endTime()] on a fine grid.
double maxSpeed(const UniformBSpline& s, double from) {
  double v = 0;
  for (double t = from; t <= s.endTime(); t += 0.005) v = std::max(v, s.evaluate(t, 1).norm());
  return v;
}

// Minimum distance [m] between two splines at equal times over [t0, t1].
double minDistance(const UniformBSpline& a, const UniformBSpline& b, double t0, double t1) {
  double d = std::numeric_limits<double>::infinity();
  for (double t = t0; t <= t1; t += 0.002) d = std::min(d, (a.evaluate(t) - b.evaluate(t)).norm());
  return d;
}

double minObstacleDistance(const UniformBSpline& s, const DistanceFunction& dist) {
  double d = std::numeric_limits<double>::infinity();
  for (double t = s.startTime(); t <= s.endTime(); t += 0.002) d = std::min(d, dist(s.evaluate(t), nullptr));
  return d;
}

// A 7-segment problem (12 control points, 6 fixed) flying +x at 1.5 m/s at z = 1.5 m near a cylinder, with two
// peers: one crossing the path from the side, one coming head-on with a small offset.
OptimizationProblem nearbyProblem() {
  OptimizationProblem pr;
  const double t0 = 10.0;
  pr.initial = lineSpline({-15, 0, 1.5}, {1.5, 0, 0}, t0, kDt, 12);
  pr.fixed = 6;
  pr.end_position = pr.initial.evaluate(pr.initial.endTime()) + Eigen::Vector3d(0.3, 0.2, 0.0);
  pr.end_velocity = Eigen::Vector3d(1.5, 0, 0);
  pr.distance = forest({{2.5, 0.5, 0.3}});
  // Own position at t: x = -15 + 1.5 t; x = 2.5 at t = 11.67 s.
  PeerTrajectory cross;
  cross.id = 2;
  cross.spline = lineSpline({2.5, -1.5 * 11.8, 1.4}, {0, 1.5, 0}, 8.0, kDt, 14);
  PeerTrajectory head_on;
  head_on.id = 3;
  head_on.spline = lineSpline({22.8, 0.2, 1.6}, {-1.5, 0, 0}, 9.0, kDt, 14);
  head_on.extra_keep_out = 0.2;
  pr.peers = {cross, head_on};
  return pr;
}

std::vector<Eigen::Vector3d> jitter(const std::vector<Eigen::Vector3d>& pts, double sigma, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector3d> out = pts;
  for (auto& p : out) p += Eigen::Vector3d(rng.normal(0, sigma), rng.normal(0, sigma), rng.normal(0, sigma));
  return out;
}

// Largest sampled magnitude of the d-th derivative of s.
double maxDerivative(const UniformBSpline& s, int d) {
  double m = 0;
  for (double t = s.startTime(); t <= s.endTime(); t += 0.01) m = std::max(m, s.evaluate(t, d).norm());
  return m;
}

// Central differences with step h against the analytic gradient of every control point (fixed ones included),
// component by component: |analytic - numeric| within 1e-6, or 1e-4 of the numeric value, or the numeric
// value's own rounding error (10 eps |f| / h, which only matters for the clamped-exponent case).
void expectGradientMatchesFiniteDifferences(const BsplineOptimizer& opt, CostTerm which, const OptimizationProblem& pr,
                                            const std::vector<Eigen::Vector3d>& pts, const char* name, bool* nonzero) {
  std::vector<Eigen::Vector3d> grad;
  const double f = opt.term(which, pr, pts, &grad);
  ASSERT_TRUE(std::isfinite(f)) << name;
  ASSERT_EQ(grad.size(), pts.size()) << name;
  const double h = 1e-6;
  const double rounding = 10.0 * std::numeric_limits<double>::epsilon() * std::abs(f) / h;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      std::vector<Eigen::Vector3d> plus = pts, minus = pts;
      plus[i][a] += h;
      minus[i][a] -= h;
      const double fd = (opt.term(which, pr, plus, nullptr) - opt.term(which, pr, minus, nullptr)) / (2 * h);
      const double an = grad[i][a];
      if (std::abs(an) > 1e-9) *nonzero = true;
      const double err = std::abs(an - fd);
      EXPECT_TRUE(err <= 1e-6 || err <= 1e-4 * std::abs(fd) || err <= rounding)
          << name << ": point " << i << " axis " << a << " analytic " << an << " numeric " << fd << " cost " << f;
    }
  }
}

TEST(BsplineOptimizer, EveryTermsGradientMatchesFiniteDifferences) {
  const OptimizationProblem pr = nearbyProblem();
  const std::pair<CostTerm, const char*> terms[] = {{CostTerm::kEndpoint, "Q_s"},
                                                    {CostTerm::kObstacle, "Q_o"},
                                                    {CostTerm::kReciprocal, "Q_c"},
                                                    {CostTerm::kQuadratic, "Q_q"},
                                                    {CostTerm::kLimits, "Q_l"}};
  bool nonzero[5] = {false, false, false, false, false};  // the test is void where a term is inactive
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto pts = jitter(pr.initial.controlPoints(), 0.05, seed);
    const UniformBSpline s(pts, kOrder, pr.initial.startTime(), kDt);
    // Each soft limit below the jittered spline's peak, the exponent there about 2: every limit is active at
    // some samples and the costs stay O(100), where finite differences are accurate.
    const auto limitBelowPeak = [&](int d) {
      const double peak = maxDerivative(s, d);
      return std::sqrt(std::max(peak * peak - 2.0, 0.25 * peak * peak));
    };
    config::BackEndParams params;
    params.collision_weight = 1.0;  // a pure scale: keeps Q_o's value O(1) for the same reason
    params.jerk_max = limitBelowPeak(3);
    params.snap_max = limitBelowPeak(4);
    OptimizerLimits limits;
    limits.v_max = limitBelowPeak(1);
    limits.a_max = limitBelowPeak(2);
    const BsplineOptimizer opt(params, limits);
    for (std::size_t k = 0; k < 5; ++k) {
      expectGradientMatchesFiniteDifferences(opt, terms[k].first, pr, pts, terms[k].second, &nonzero[k]);
    }
  }
  for (std::size_t k = 0; k < 5; ++k) EXPECT_TRUE(nonzero[k]) << terms[k].second << " was inactive everywhere";
}

TEST(BsplineOptimizer, LimitGradientStaysExactBeyondTheExponentClamp) {
  // Jerk and snap limits far below the spline's put the exponent above the clamp (30): value and gradient
  // stay finite and consistent.
  const OptimizationProblem pr = nearbyProblem();
  config::BackEndParams params;
  params.jerk_max = 0.5;
  params.snap_max = 0.5;
  const BsplineOptimizer opt(params, OptimizerLimits{});
  const auto pts = jitter(pr.initial.controlPoints(), 0.3, 9);
  std::vector<Eigen::Vector3d> grad;
  const double f = opt.term(CostTerm::kLimits, pr, pts, &grad);
  EXPECT_TRUE(std::isfinite(f));
  EXPECT_GT(f, std::exp(30.0));  // some sample is beyond the clamp
  bool nonzero = false;
  expectGradientMatchesFiniteDifferences(opt, CostTerm::kLimits, pr, pts, "Q_l clamped", &nonzero);
  EXPECT_TRUE(nonzero);
}

TEST(BsplineOptimizer, TotalIsTheSumOfTheModesTerms) {
  const OptimizationProblem pr = nearbyProblem();
  const auto pts = jitter(pr.initial.controlPoints(), 0.15, 4);
  for (bool reciprocal : {true, false}) {
    OptimizerLimits limits;
    limits.reciprocal = reciprocal;
    config::BackEndParams params;
    params.snap_max = 40.0;
    const BsplineOptimizer opt(params, limits);
    double sum = 0;
    std::vector<Eigen::Vector3d> sum_grad(pts.size(), Eigen::Vector3d::Zero()), g;
    for (CostTerm t :
         {CostTerm::kEndpoint, CostTerm::kObstacle, CostTerm::kReciprocal, CostTerm::kQuadratic, CostTerm::kLimits}) {
      sum += opt.term(t, pr, pts, &g);
      for (std::size_t i = 0; i < pts.size(); ++i) sum_grad[i] += g[i];
    }
    std::vector<Eigen::Vector3d> total_grad;
    const double total = opt.total(pr, pts, &total_grad);
    EXPECT_NEAR(total, sum, 1e-9 * std::abs(sum));
    for (std::size_t i = 0; i < pts.size(); ++i)
      EXPECT_LT((total_grad[i] - sum_grad[i]).norm(), 1e-9 * (1 + sum_grad[i].norm()));
    const double qc = opt.term(CostTerm::kReciprocal, pr, pts, nullptr);
    if (reciprocal) {
      EXPECT_GT(qc, 0.0);  // the peers are inside d_uav at some samples
    } else {
      EXPECT_EQ(qc, 0.0);  // the usenko mode has no Q_c
    }
  }
}

TEST(BsplineOptimizer, QuadraticTermIsTheIntegralOfSquaredDerivatives) {
  config::BackEndParams params;
  params.acceleration_weight = 0.3;
  params.jerk_weight = 0.2;
  params.snap_weight = 0.05;
  const BsplineOptimizer opt(params, OptimizerLimits{});
  Rng rng(17);
  for (double dt : {0.3, 0.5, 0.8}) {
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < 11; ++i) pts.emplace_back(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0, 3));
    OptimizationProblem pr;
    pr.initial = UniformBSpline(pts, kOrder, 4.0, dt);
    // Composite 5-point Gauss-Legendre, 8 panels per segment (exact up to degree 9 per panel; the integrand is
    // a polynomial of degree <= 6 per segment, so this is exact up to rounding).
    const double xg[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
    const double wg[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                          0.2369268850561891};
    const int panels = 8 * pr.initial.segments();
    const double h = (pr.initial.endTime() - pr.initial.startTime()) / panels;
    double integral = 0;
    for (int k = 0; k < panels; ++k) {
      const double mid = pr.initial.startTime() + (k + 0.5) * h;
      for (int g = 0; g < 5; ++g) {
        const double t = mid + 0.5 * h * xg[g];
        const double f = params.acceleration_weight * pr.initial.evaluate(t, 2).squaredNorm() +
                         params.jerk_weight * pr.initial.evaluate(t, 3).squaredNorm() +
                         params.snap_weight * pr.initial.evaluate(t, 4).squaredNorm();
        integral += 0.5 * h * wg[g] * f;
      }
    }
    const double q = opt.term(CostTerm::kQuadratic, pr, pts, nullptr);
    EXPECT_GT(q, 0.0);
    EXPECT_NEAR(q, integral, 1e-9 * integral) << "dt " << dt;
  }
}

TEST(BsplineOptimizer, EndpointTermIsTheErrorAtTheHorizonsEnd) {
  const OptimizationProblem pr = nearbyProblem();
  const BsplineOptimizer opt(config::BackEndParams{}, OptimizerLimits{});
  const auto pts = jitter(pr.initial.controlPoints(), 0.2, 5);
  const UniformBSpline s(pts, kOrder, pr.initial.startTime(), kDt);
  const double expected = 100.0 * (s.evaluate(s.endTime()) - pr.end_position).squaredNorm() +
                          10.0 * (s.evaluate(s.endTime(), 1) - pr.end_velocity).squaredNorm();
  EXPECT_NEAR(opt.term(CostTerm::kEndpoint, pr, pts, nullptr), expected, 1e-9 * expected);
}

TEST(BsplineOptimizer, TermValuesOnAHoveringVehicle) {
  // All control points equal: the spline hovers at p, every derivative is zero. The sampled terms then count
  // their samples: 10 per segment over 7 segments plus the end, 71.
  const Eigen::Vector3d p(0, 0, 1);
  OptimizationProblem pr;
  pr.initial = UniformBSpline(std::vector<Eigen::Vector3d>(12, p), kOrder, 2.0, kDt);
  pr.end_position = p + Eigen::Vector3d(0.3, 0, 0);
  pr.end_velocity = Eigen::Vector3d(0, 0.5, 0);
  pr.distance = [](const Eigen::Vector3d&, Eigen::Vector3d* g) {
    if (g) *g = Eigen::Vector3d(0, 0, 1);
    return 0.5;  // [m], inside collision_distance (0.8 m)
  };
  PeerTrajectory peer;
  peer.spline = UniformBSpline(std::vector<Eigen::Vector3d>(6, p + Eigen::Vector3d(0.8, 0, 0)), kOrder, 0.0, kDt);
  peer.extra_keep_out = 0.1;  // D = 1.1 m
  pr.peers = {peer};
  const config::BackEndParams params;
  const OptimizerLimits limits;
  const BsplineOptimizer opt(params, limits);
  const auto& pts = pr.initial.controlPoints();
  const double samples = 71;
  EXPECT_NEAR(opt.term(CostTerm::kObstacle, pr, pts, nullptr),
              samples * params.collision_weight * 0.5 * 0.3 * 0.3 / params.collision_distance, 1e-6);
  EXPECT_NEAR(opt.term(CostTerm::kReciprocal, pr, pts, nullptr),
              samples * limits.lambda_c * (std::exp((1.1 * 1.1 - 0.8 * 0.8) / limits.tau) - 1), 1e-9);
  EXPECT_NEAR(opt.term(CostTerm::kEndpoint, pr, pts, nullptr),
              params.endpoint_position_weight * 0.09 + params.endpoint_velocity_weight * 0.25, 1e-9);
  EXPECT_NEAR(opt.term(CostTerm::kQuadratic, pr, pts, nullptr), 0.0, 1e-9);
  EXPECT_NEAR(opt.term(CostTerm::kLimits, pr, pts, nullptr), 0.0, 1e-12);
  // The peer's extra keep-out counts: without it (D = d_uav = 1 m) the cost is smaller; beyond D it is zero.
  pr.peers[0].extra_keep_out = 0.0;
  EXPECT_NEAR(opt.term(CostTerm::kReciprocal, pr, pts, nullptr),
              samples * limits.lambda_c * (std::exp((1.0 - 0.8 * 0.8) / limits.tau) - 1), 1e-9);
  pr.peers[0].spline =
      UniformBSpline(std::vector<Eigen::Vector3d>(6, p + Eigen::Vector3d(0, 1.01, 0)), kOrder, 0.0, kDt);
  EXPECT_EQ(opt.term(CostTerm::kReciprocal, pr, pts, nullptr), 0.0);
  // Outside collision_distance Q_o is zero.
  pr.distance = [](const Eigen::Vector3d&, Eigen::Vector3d* g) {
    if (g) *g = Eigen::Vector3d(0, 0, 1);
    return 0.81;
  };
  EXPECT_EQ(opt.term(CostTerm::kObstacle, pr, pts, nullptr), 0.0);
}

TEST(BsplineOptimizer, ReciprocalTermComparesEqualAbsoluteTimes) {
  // A peer that passes through the own (hovering) position only before the own horizon starts costs nothing
  // (its spline ends at 4.5 s, 2.25 m past, and rests there); the same peer shifted in time to pass inside the
  // horizon does.
  const Eigen::Vector3d p(0, 0, 1);
  OptimizationProblem pr;
  pr.initial = UniformBSpline(std::vector<Eigen::Vector3d>(12, p), kOrder, 10.0, kDt);  // [10, 13.5] s
  PeerTrajectory peer;
  peer.spline = lineSpline(p - Eigen::Vector3d(1.5 * 3.0, 0, 0), {1.5, 0, 0}, 0.0, kDt, 14);  // at p at t = 3 s
  pr.peers = {peer};
  const BsplineOptimizer opt(config::BackEndParams{}, OptimizerLimits{});
  EXPECT_EQ(opt.term(CostTerm::kReciprocal, pr, pr.initial.controlPoints(), nullptr), 0.0);
  pr.peers[0].spline = lineSpline(p - Eigen::Vector3d(1.5 * 12.0, 0, 0), {1.5, 0, 0}, 8.0, kDt, 14);  // t = 12 s
  EXPECT_GT(opt.term(CostTerm::kReciprocal, pr, pr.initial.controlPoints(), nullptr), 0.0);
}

TEST(BsplineOptimizer, FixedPointsNeverMoveAndTheResultIsFinite) {
  for (bool reciprocal : {true, false}) {
    for (std::uint64_t seed = 1; seed <= 8; ++seed) {
      OptimizationProblem pr = nearbyProblem();
      pr.fixed = 3 + static_cast<int>(seed % 5);  // 3..7 fixed points
      pr.initial = UniformBSpline(jitter(pr.initial.controlPoints(), 0.2, seed), kOrder, pr.initial.startTime(), kDt);
      OptimizerLimits limits;
      limits.reciprocal = reciprocal;
      const BsplineOptimizer opt(config::BackEndParams{}, limits);
      const OptimizationResult r = opt.optimize(pr);
      ASSERT_EQ(r.spline.controlPoints().size(), pr.initial.controlPoints().size());
      for (int i = 0; i < pr.fixed; ++i) {
        EXPECT_EQ(r.spline.controlPoints()[static_cast<std::size_t>(i)],
                  pr.initial.controlPoints()[static_cast<std::size_t>(i)])
            << "seed " << seed << " point " << i;
      }
      for (const auto& p : r.spline.controlPoints()) EXPECT_TRUE(p.allFinite());
      EXPECT_EQ(r.spline.order(), kOrder);
      EXPECT_EQ(r.spline.startTime(), pr.initial.startTime());
      EXPECT_EQ(r.spline.knotInterval(), pr.initial.knotInterval());
      EXPECT_LE(r.cost, r.initial_cost);
      EXPECT_GT(r.evaluations, 0);
      EXPECT_TRUE(std::isfinite(r.cost));
      // The reported cost is total() at the result.
      EXPECT_NEAR(r.cost, opt.total(pr, r.spline.controlPoints(), nullptr), 1e-9 * (1 + r.cost));
      EXPECT_FALSE(r.message.empty());
    }
  }
}

TEST(BsplineOptimizer, BadInputsAreRefusedOrSurvived) {
  const BsplineOptimizer opt(config::BackEndParams{}, OptimizerLimits{});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  // Non-finite initial control points (each axis, NaN and inf): refused, the initial spline comes back.
  for (double bad : {nan, inf, -inf}) {
    for (int axis = 0; axis < 3; ++axis) {
      OptimizationProblem pr = nearbyProblem();
      auto pts = pr.initial.controlPoints();
      pts[8][axis] = bad;
      pr.initial = UniformBSpline(pts, kOrder, pr.initial.startTime(), kDt);
      const OptimizationResult r = opt.optimize(pr);
      EXPECT_NE(r.message.find("invalid"), std::string::npos);
      EXPECT_EQ(r.evaluations, 0);
    }
  }
  // Non-finite targets.
  for (int which = 0; which < 2; ++which) {
    OptimizationProblem pr = nearbyProblem();
    (which ? pr.end_velocity : pr.end_position).y() = nan;
    const OptimizationResult r = opt.optimize(pr);
    EXPECT_NE(r.message.find("invalid"), std::string::npos);
    EXPECT_EQ(r.spline.controlPoints(), pr.initial.controlPoints());
  }
  // Wrong order, empty spline, negative fixed count.
  {
    OptimizationProblem pr = nearbyProblem();
    pr.initial = UniformBSpline(pr.initial.controlPoints(), 4, pr.initial.startTime(), kDt);
    EXPECT_NE(opt.optimize(pr).message.find("invalid"), std::string::npos);
    EXPECT_THROW(opt.total(pr, pr.initial.controlPoints(), nullptr), std::invalid_argument);
    pr.initial = UniformBSpline();
    EXPECT_NE(opt.optimize(pr).message.find("invalid"), std::string::npos);
    pr = nearbyProblem();
    pr.fixed = -1;
    EXPECT_NE(opt.optimize(pr).message.find("invalid"), std::string::npos);
  }
  // term() with the wrong number of points.
  {
    const OptimizationProblem pr = nearbyProblem();
    std::vector<Eigen::Vector3d> pts = pr.initial.controlPoints();
    pts.pop_back();
    EXPECT_THROW(opt.term(CostTerm::kObstacle, pr, pts, nullptr), std::invalid_argument);
  }
  // Everything fixed: nothing to do, the spline comes back unchanged with its cost.
  {
    OptimizationProblem pr = nearbyProblem();
    pr.fixed = 12;
    const OptimizationResult r = opt.optimize(pr);
    EXPECT_EQ(r.spline.controlPoints(), pr.initial.controlPoints());
    EXPECT_EQ(r.cost, r.initial_cost);
    pr.fixed = 100;
    EXPECT_EQ(opt.optimize(pr).spline.controlPoints(), pr.initial.controlPoints());
  }
  // Nothing fixed, no distance function, no peers, an empty peer: all fine.
  {
    OptimizationProblem pr = nearbyProblem();
    pr.fixed = 0;
    pr.distance = nullptr;
    pr.peers.push_back(PeerTrajectory{});
    const OptimizationResult r = opt.optimize(pr);
    for (const auto& p : r.spline.controlPoints()) EXPECT_TRUE(p.allFinite());
    EXPECT_EQ(r.min_obstacle_distance, inf);
    pr.peers.clear();
    EXPECT_EQ(opt.optimize(pr).min_peer_distance, inf);
  }
  // A distance field that answers NaN or infinity in places, and non-finite gradients: the result stays finite.
  for (double bad : {nan, inf, -inf}) {
    OptimizationProblem pr = nearbyProblem();
    const DistanceFunction good = pr.distance;
    pr.distance = [good, bad](const Eigen::Vector3d& p, Eigen::Vector3d* g) {
      if (p.x() > 1.0 && p.x() < 3.0) {
        if (g) *g = Eigen::Vector3d::Constant(bad);
        return bad;
      }
      if (p.x() > 3.0 && p.x() < 4.0) {
        const double d = good(p, g);
        if (g) g->x() = bad;
        return d;
      }
      return good(p, g);
    };
    const OptimizationResult r = opt.optimize(pr);
    for (const auto& p : r.spline.controlPoints()) EXPECT_TRUE(p.allFinite());
    EXPECT_TRUE(std::isfinite(r.cost));
  }
}

TEST(BsplineOptimizer, KeepsTheVelocityLimitWhenTheTargetAsksForMore) {
  // The vehicle flies at v_max = 1.5 m/s; the endpoint target sits where 1.7 m/s would take it and asks for
  // 1.7 m/s there. The soft limit must win: sampled speed <= 1.1 v_max (without Q_l the result reaches
  // ~1.95 m/s). Several headings, since the limit is on |v|, not per axis.
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    Rng rng(seed);
    const Eigen::Vector3d dir =
        Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), 0.2 * rng.uniform(-1, 1)).normalized();
    OptimizationProblem pr;
    pr.initial = lineSpline({0, 0, 2}, 1.5 * dir, 0.0, kDt, 12);
    pr.fixed = 6;
    pr.end_position = Eigen::Vector3d(0, 0, 2) + 1.7 * dir * pr.initial.endTime();
    pr.end_velocity = 1.7 * dir;
    const OptimizerLimits limits;  // v_max 1.5 m/s
    const BsplineOptimizer opt(config::BackEndParams{}, limits);
    const OptimizationResult r = opt.optimize(pr);
    // The end did not fall back from where v_max takes it ...
    EXPECT_LT((r.spline.evaluate(r.spline.endTime()) - pr.end_position).norm(),
              1.01 * (pr.initial.evaluate(pr.initial.endTime()) - pr.end_position).norm());
    // ... without breaking the limit.
    EXPECT_LE(maxSpeed(r.spline, r.spline.startTime()), 1.1 * limits.v_max) << "seed " << seed << ": " << r.message;
  }
}

TEST(BsplineOptimizer, KeepsTheVelocityLimitOnADetour) {
  // A trunk beside the 1.5 m/s line: going around it on schedule would need more speed than v_max (without
  // Q_l the result reaches ~1.77 m/s).
  OptimizationProblem pr;
  pr.initial = lineSpline({0, 0, 1.5}, {1.5, 0, 0}, 0.0, kDt, 12);
  pr.fixed = 6;
  pr.end_position = pr.initial.evaluate(pr.initial.endTime());
  pr.end_velocity = Eigen::Vector3d(1.5, 0, 0);
  pr.distance = forest({{4.0, 0.25, 0.3}});
  const OptimizerLimits limits;
  const BsplineOptimizer opt(config::BackEndParams{}, limits);
  const OptimizationResult r = opt.optimize(pr);
  EXPECT_GT(r.min_obstacle_distance, 0.5);
  EXPECT_LE(maxSpeed(r.spline, r.spline.startTime()), 1.1 * limits.v_max) << r.message;
}

TEST(BsplineOptimizer, ClearanceImprovesAroundAnObstacleOnTheLine) {
  // Fig. 4: the polynomial (here a straight line at 1.5 m/s, z = 1.5 m) passes through a trunk; the optimised
  // spline goes around it and still ends near the target.
  for (double offset : {-0.15, 0.1, 0.25}) {
    OptimizationProblem pr;
    pr.initial = lineSpline({0, 0, 1.5}, {1.5, 0, 0}, 0.0, kDt, 12);  // x from 0 to 5.25 m over 3.5 s
    pr.fixed = 6;
    pr.end_position = pr.initial.evaluate(pr.initial.endTime());
    pr.end_velocity = Eigen::Vector3d(1.5, 0, 0);
    pr.distance = forest({{4.0, offset, 0.3}});  // reached at t = 2.7 s, well after the fixed part
    const double before = minObstacleDistance(pr.initial, pr.distance);
    ASSERT_LT(before, 0.0);
    const BsplineOptimizer opt(config::BackEndParams{}, OptimizerLimits{});
    const OptimizationResult r = opt.optimize(pr);
    const double after = minObstacleDistance(r.spline, pr.distance);
    EXPECT_GT(after, 0.5) << "offset " << offset << ": " << r.message;
    EXPECT_NEAR(r.min_obstacle_distance, after, 0.02);
    // The detour is ~1 m wide at the trunk, 1.25 m before the end, and already at v_max: the end falls behind
    // and aside by less than a metre (the speed limit wins over the endpoint target).
    EXPECT_LT((r.spline.evaluate(r.spline.endTime()) - pr.end_position).norm(), 1.0) << "offset " << offset;
  }
}

// Fig. 8: A flies (0,0,1) -> (10,0,1), B the reverse (0.05 m to the side so the symmetric case can break), both
// at 1 m/s, meeting at x = 5 m at t = 5 s. Each plans a 7-segment horizon starting at t = 3 s from its straight
// line; they take turns optimising against the other's latest spline, as the swarm does by sharing
// trajectories. Each peer gets `keep_out` [m] on top of d_uav. Returns the minimum distance [m] between the
// final splines over the horizon.
double headOn(const OptimizerLimits& limits, double keep_out, int rounds) {
  const double t0 = 3.0;
  const Eigen::Vector3d a0(0, 0, 1), b0(10, 0.05, 1);
  const Eigen::Vector3d va(1, 0, 0), vb(-1, 0, 0);
  UniformBSpline a = lineSpline(a0, va, t0, kDt, 12);
  UniformBSpline b = lineSpline(b0, vb, t0, kDt, 12);
  const BsplineOptimizer opt(config::BackEndParams{}, limits);
  const auto plan = [&](const UniformBSpline& own, const UniformBSpline& other, const Eigen::Vector3d& start,
                        const Eigen::Vector3d& v) {
    OptimizationProblem pr;
    pr.initial = own;
    pr.fixed = 6;
    pr.end_position = start + v * own.endTime();  // the guidance line at the horizon's end
    pr.end_velocity = v;
    PeerTrajectory peer;
    peer.spline = other;
    peer.extra_keep_out = keep_out;
    pr.peers = {peer};
    const OptimizationResult r = opt.optimize(pr);
    EXPECT_TRUE(r.spline.controlPoints().back().allFinite());
    return r.spline;
  };
  for (int round = 0; round < rounds; ++round) {
    a = plan(a, b, a0, va);
    b = plan(b, a, b0, vb);
  }
  return minDistance(a, b, a.startTime(), a.endTime());
}

TEST(BsplineOptimizer, HeadOnVehiclesKeepDuavWithTheReciprocalTerm) {
  ASSERT_LT(minDistance(lineSpline({0, 0, 1}, {1, 0, 0}, 3.0, kDt, 12),
                        lineSpline({10, 0.05, 1}, {-1, 0, 0}, 3.0, kDt, 12), 3.0, 6.5),
            0.1);
  // A penalty that is zero from D on leaves the optimum on D itself (0.997 m on the fine grid without a
  // margin): the vehicles keep d_uav with the peer margin the swarm adds to every peer (peer_margin_m, for
  // tracking error). With the default lambda_c and with the old, 100x weaker one.
  const double margin = config::BackEndParams{}.peer_margin;
  OptimizerLimits proposed;
  EXPECT_GE(headOn(proposed, margin, 3), proposed.d_uav);
  proposed.lambda_c = 10.0;
  EXPECT_GE(headOn(proposed, margin, 3), proposed.d_uav);
  OptimizerLimits usenko;
  usenko.reciprocal = false;
  EXPECT_LT(headOn(usenko, margin, 3), usenko.d_uav);
}

}  // namespace
}  // namespace swarm::back_end
