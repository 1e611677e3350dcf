// The closed-form minimum-snap polynomial (Richter et al. 2016): it meets its boundary conditions, is
// continuous up to snap at every knot, has the cost and the curve of an independently built KKT solve on the
// raw coefficients, is a minimum along every feasible direction, its time allocation and limit stretching keep
// v_max / a_max, and every class of bad input is refused.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "agent/back_end/min_snap.hpp"
#include "common/core/random.hpp"

namespace swarm::back_end {
namespace {

using Waypoints = std::vector<Eigen::Vector3d>;
constexpr Eigen::Index kN = PiecewisePolynomial::kOrder;

// A 3-D path with uneven segment lengths and durations, and a moving, accelerating start.
struct Problem {
  Waypoints waypoints;
  std::vector<double> durations;  // [s]
  StartState start;
  double start_time = 0.0;  // [s]
};

Problem sampleProblem() {
  Problem p;
  p.waypoints = {{0.0, 0.0, 1.0}, {2.0, 1.0, 1.5}, {3.0, -1.0, 2.0}, {5.0, -0.5, 1.0}, {6.0, 1.5, 1.2}};
  p.durations = {1.2, 0.8, 1.5, 1.0};
  p.start.velocity = {0.5, -0.3, 0.2};
  p.start.acceleration = {0.1, 0.4, -0.2};
  p.start_time = 3.25;
  return p;
}

// j! / (j - k)!, written out again here so the tests do not share the implementation's helpers.
double falling(int j, int k) {
  double r = 1.0;
  for (int q = 0; q < k; ++q) r *= j - q;
  return k > j ? 0.0 : r;
}

// The derivative-th derivative of one axis of a raw coefficient vector at local time tau.
Eigen::RowVectorXd derivativeRow(double tau, int derivative) {
  Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(kN);
  for (int j = derivative; j < kN; ++j) row[j] = falling(j, derivative) * std::pow(tau, j - derivative);
  return row;
}

// Q(T) of the raw coefficients: integral_0^T (p'''')^2 dtau.
Eigen::MatrixXd snapCostMatrix(double duration) {
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(kN, kN);
  for (int i = 4; i < kN; ++i) {
    for (int j = 4; j < kN; ++j) {
      q(i, j) = falling(i, 4) * falling(j, 4) * std::pow(duration, i + j - 7) / (i + j - 7);
    }
  }
  return q;
}

// The same problem as an equality-constrained QP on the stacked raw coefficients of one axis (10 per segment):
// minimise c^T Q c subject to waypoint positions at both ends of every segment, the start's velocity and
// acceleration, rest at the end (derivatives 1..4) and continuity of derivatives 1..4 at interior knots.
struct RawQp {
  Eigen::MatrixXd q;            // block-diagonal cost
  Eigen::MatrixXd constraints;  // A_eq, the same for every axis
  Eigen::MatrixXd rhs;          // b_eq, one column per axis
};

RawQp rawQp(const Problem& p) {
  const auto segments = static_cast<Eigen::Index>(p.durations.size());
  const Eigen::Index unknowns = kN * segments;
  const Eigen::Index rows = 2 * segments + 2 + 4 + 4 * (segments - 1);
  RawQp qp{Eigen::MatrixXd::Zero(unknowns, unknowns), Eigen::MatrixXd::Zero(rows, unknowns),
           Eigen::MatrixXd::Zero(rows, 3)};
  Eigen::Index row = 0;
  for (Eigen::Index i = 0; i < segments; ++i) {
    const double t = p.durations[static_cast<std::size_t>(i)];
    qp.q.block(kN * i, kN * i, kN, kN) = snapCostMatrix(t);
    qp.constraints.block(row, kN * i, 1, kN) = derivativeRow(0.0, 0);
    qp.rhs.row(row++) = p.waypoints[static_cast<std::size_t>(i)].transpose();
    qp.constraints.block(row, kN * i, 1, kN) = derivativeRow(t, 0);
    qp.rhs.row(row++) = p.waypoints[static_cast<std::size_t>(i) + 1].transpose();
  }
  qp.constraints.block(row, 0, 1, kN) = derivativeRow(0.0, 1);
  qp.rhs.row(row++) = p.start.velocity.transpose();
  qp.constraints.block(row, 0, 1, kN) = derivativeRow(0.0, 2);
  qp.rhs.row(row++) = p.start.acceleration.transpose();
  for (int k = 1; k <= 4; ++k) {
    qp.constraints.block(row++, kN * (segments - 1), 1, kN) = derivativeRow(p.durations.back(), k);
  }
  for (Eigen::Index i = 0; i + 1 < segments; ++i) {
    for (int k = 1; k <= 4; ++k) {
      qp.constraints.block(row, kN * i, 1, kN) = derivativeRow(p.durations[static_cast<std::size_t>(i)], k);
      qp.constraints.block(row++, kN * (i + 1), 1, kN) = -derivativeRow(0.0, k);
    }
  }
  EXPECT_EQ(row, rows);
  return qp;
}

// KKT system [2Q A^T; A 0] [c; lambda] = [0; b], solved for the three axes at once.
Eigen::MatrixXd solveKkt(const RawQp& qp) {
  const Eigen::Index n = qp.q.rows();
  const Eigen::Index m = qp.constraints.rows();
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + m, n + m);
  kkt.topLeftCorner(n, n) = 2.0 * qp.q;
  kkt.topRightCorner(n, m) = qp.constraints.transpose();
  kkt.bottomLeftCorner(m, n) = qp.constraints;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + m, 3);
  rhs.bottomRows(m) = qp.rhs;
  return kkt.fullPivLu().solve(rhs).topRows(n);
}

// Stacked raw coefficients (10 per segment, one column per axis) <-> PiecewisePolynomial.
Eigen::MatrixXd stack(const PiecewisePolynomial& poly) {
  Eigen::MatrixXd c(kN * poly.segments(), 3);
  for (Eigen::Index i = 0; i < poly.segments(); ++i)
    c.middleRows(kN * i, kN) = poly.coefficients()[static_cast<std::size_t>(i)];
  return c;
}

PiecewisePolynomial unstack(const Eigen::MatrixXd& c, const Problem& p) {
  std::vector<Eigen::Matrix<double, 10, 3>> blocks;
  for (std::size_t i = 0; i < p.durations.size(); ++i)
    blocks.emplace_back(c.middleRows(kN * static_cast<Eigen::Index>(i), kN));
  return PiecewisePolynomial(p.start_time, p.durations, blocks);
}

double quadraticCost(const Eigen::MatrixXd& q, const Eigen::MatrixXd& c) { return (c.transpose() * q * c).trace(); }

std::vector<double> knotTimes(const PiecewisePolynomial& poly) {
  std::vector<double> t{poly.startTime()};
  for (double d : poly.durations()) t.push_back(t.back() + d);
  return t;
}

// Max sampled |derivative| with a fine fixed step [s], independent of PiecewisePolynomial's own sampling.
double sampledMax(const PiecewisePolynomial& poly, int derivative, double step = 1e-3) {
  double best = 0.0;
  for (double t = poly.startTime(); t <= poly.endTime(); t += step)
    best = std::max(best, poly.evaluate(t, derivative).norm());
  return std::max(best, poly.evaluate(poly.endTime(), derivative).norm());
}

// 1. Boundary conditions.
TEST(MinSnap, PassesWaypointsStartsInTheStartStateAndEndsAtRest) {
  const Problem p = sampleProblem();
  const PiecewisePolynomial poly = minSnap(p.waypoints, p.durations, p.start, p.start_time);
  ASSERT_EQ(poly.segments(), 4);
  EXPECT_DOUBLE_EQ(poly.startTime(), p.start_time);
  EXPECT_NEAR(poly.endTime(), p.start_time + 4.5, 1e-12);
  const std::vector<double> knots = knotTimes(poly);
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    EXPECT_LT((poly.evaluate(knots[i]) - p.waypoints[i]).norm(), 1e-6) << "waypoint " << i;
  }
  // Each segment's own polynomial at its two ends, not just the one evaluate() picks at a knot.
  for (int i = 0; i < poly.segments(); ++i) {
    const auto& c = poly.coefficients()[static_cast<std::size_t>(i)];
    const double t = p.durations[static_cast<std::size_t>(i)];
    EXPECT_LT((c.transpose() * derivativeRow(0.0, 0).transpose() - p.waypoints[static_cast<std::size_t>(i)]).norm(),
              1e-6);
    EXPECT_LT((c.transpose() * derivativeRow(t, 0).transpose() - p.waypoints[static_cast<std::size_t>(i + 1)]).norm(),
              1e-6);
  }
  EXPECT_LT((poly.evaluate(p.start_time, 1) - p.start.velocity).norm(), 1e-6);
  EXPECT_LT((poly.evaluate(p.start_time, 2) - p.start.acceleration).norm(), 1e-6);
  for (int k = 1; k <= 4; ++k) EXPECT_LT(poly.evaluate(poly.endTime(), k).norm(), 1e-6) << "derivative " << k;
}

TEST(MinSnap, SingleSegmentFromRestToRest) {
  const Waypoints w{{1.0, 2.0, 3.0}, {4.0, -2.0, 3.5}};
  const PiecewisePolynomial poly = minSnap(w, {2.0}, StartState{}, 0.0);
  EXPECT_LT((poly.evaluate(0.0) - w[0]).norm(), 1e-9);
  EXPECT_LT((poly.evaluate(2.0) - w[1]).norm(), 1e-9);
  for (int k = 1; k <= 2; ++k) EXPECT_LT(poly.evaluate(0.0, k).norm(), 1e-9);
  for (int k = 1; k <= 4; ++k) EXPECT_LT(poly.evaluate(2.0, k).norm(), 1e-9);
  // From rest to rest the optimum stays on the straight line and never moves backwards along it.
  const Eigen::Vector3d dir = (w[1] - w[0]).normalized();
  double last = -1.0;
  for (double t = 0.0; t <= 2.0; t += 0.01) {
    const Eigen::Vector3d offset = poly.evaluate(t) - w[0];
    EXPECT_LT((offset - offset.dot(dir) * dir).norm(), 1e-9);
    EXPECT_GE(offset.dot(dir), last - 1e-9);
    last = offset.dot(dir);
  }
}

TEST(MinSnap, RestsAtTheBoundariesOutsideItsInterval) {
  const Problem p = sampleProblem();
  const PiecewisePolynomial poly = minSnap(p.waypoints, p.durations, p.start, p.start_time);
  EXPECT_LT((poly.evaluate(p.start_time - 5.0) - p.waypoints.front()).norm(), 1e-9);
  EXPECT_LT((poly.evaluate(poly.endTime() + 5.0) - p.waypoints.back()).norm(), 1e-9);
  for (int k = 1; k <= 4; ++k) {
    EXPECT_EQ(poly.evaluate(p.start_time - 1e-3, k).norm(), 0.0);
    EXPECT_EQ(poly.evaluate(poly.endTime() + 1e-3, k).norm(), 0.0);
  }
  EXPECT_TRUE(PiecewisePolynomial().evaluate(1.0).isZero());
}

// 2. Continuity up to snap.
TEST(MinSnap, ContinuousUpToSnapAtEveryInteriorKnot) {
  // Durations over two orders of magnitude too, for conditioning.
  Problem uneven = sampleProblem();
  uneven.durations = {0.5, 10.0, 0.7, 6.0};
  for (const Problem& p : {sampleProblem(), uneven}) {
    const PiecewisePolynomial poly = minSnap(p.waypoints, p.durations, p.start, p.start_time);
    const std::vector<double> knots = knotTimes(poly);
    for (int i = 0; i + 1 < poly.segments(); ++i) {
      const auto& before = poly.coefficients()[static_cast<std::size_t>(i)];
      const auto& after = poly.coefficients()[static_cast<std::size_t>(i) + 1];
      for (int k = 0; k <= 4; ++k) {
        const Eigen::Vector3d left =
            before.transpose() * derivativeRow(p.durations[static_cast<std::size_t>(i)], k).transpose();
        const Eigen::Vector3d right = after.transpose() * derivativeRow(0.0, k).transpose();
        EXPECT_LT((left - right).norm(), 1e-6 * (1.0 + right.norm())) << "knot " << i + 1 << " derivative " << k;
        // Through the public evaluate() as well, just either side of the knot.
        const double t = knots[static_cast<std::size_t>(i) + 1];
        EXPECT_LT((poly.evaluate(t - 1e-9, k) - poly.evaluate(t + 1e-9, k)).norm(), 1e-5 * (1.0 + right.norm()));
      }
    }
    EXPECT_LT((poly.evaluate(knots.back()) - p.waypoints.back()).norm(), 1e-6);
    for (int k = 1; k <= 4; ++k) EXPECT_LT(poly.evaluate(knots.back(), k).norm(), 1e-6);
  }
}

// 3. Same optimum as the QP on the raw coefficients.
TEST(MinSnap, CostAndCurveMatchTheKktSolutionOfTheRawQp) {
  Problem two = sampleProblem();
  two.waypoints.resize(2);
  two.durations.resize(1);
  for (const Problem& p : {sampleProblem(), two}) {
    const PiecewisePolynomial poly = minSnap(p.waypoints, p.durations, p.start, p.start_time);
    const RawQp qp = rawQp(p);
    const Eigen::MatrixXd c_kkt = solveKkt(qp);
    ASSERT_LT((qp.constraints * c_kkt - qp.rhs).norm(), 1e-8);
    const double kkt_cost = quadraticCost(qp.q, c_kkt);
    EXPECT_NEAR(poly.snapCost(), kkt_cost, 1e-6 * kkt_cost);
    EXPECT_NEAR(quadraticCost(qp.q, stack(poly)), kkt_cost, 1e-6 * kkt_cost);
    const PiecewisePolynomial reference = unstack(c_kkt, p);
    for (double t = p.start_time; t <= poly.endTime(); t += 0.01) {
      EXPECT_LT((poly.evaluate(t) - reference.evaluate(t)).norm(), 1e-6) << "t=" << t;
    }
  }
}

TEST(MinSnap, SnapCostIsTheIntegralOfSquaredSnap) {
  const Problem p = sampleProblem();
  const PiecewisePolynomial poly = minSnap(p.waypoints, p.durations, p.start, p.start_time);
  // Composite Simpson per segment on evaluate(t, 4).
  double integral = 0.0;
  const std::vector<double> knots = knotTimes(poly);
  for (int i = 0; i < poly.segments(); ++i) {
    const int steps = 2000;
    const double h = p.durations[static_cast<std::size_t>(i)] / steps;
    const auto& c = poly.coefficients()[static_cast<std::size_t>(i)];
    for (int s = 0; s <= steps; ++s) {
      const double w = (s == 0 || s == steps) ? 1.0 : (s % 2 ? 4.0 : 2.0);
      integral += w * h / 3.0 * (c.transpose() * derivativeRow(s * h, 4).transpose()).squaredNorm();
    }
  }
  EXPECT_GT(integral, 0.0);
  EXPECT_NEAR(poly.snapCost(), integral, 1e-8 * integral);
}

// 4. A minimum along every feasible direction.
TEST(MinSnap, EveryFeasiblePerturbationIncreasesTheCost) {
  const Problem p = sampleProblem();
  const PiecewisePolynomial poly = minSnap(p.waypoints, p.durations, p.start, p.start_time);
  const RawQp qp = rawQp(p);
  const Eigen::MatrixXd c = stack(poly);
  // Directions that keep every constraint: the null space of A_eq (4n - 2 of them per axis).
  const Eigen::MatrixXd null_space = qp.constraints.fullPivLu().kernel();
  ASSERT_EQ(null_space.cols(), 4 * poly.segments() - 2);
  // First-order optimality: the cost gradient 2 Q c has no component along a feasible direction.
  const Eigen::MatrixXd gradient = 2.0 * qp.q * c;
  EXPECT_LT((null_space.transpose() * gradient).norm(), 1e-7 * null_space.norm() * gradient.norm());

  Rng rng(20160101);
  const double cost = poly.snapCost();
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd weights(null_space.cols(), 3);
    for (Eigen::Index i = 0; i < weights.size(); ++i) weights.data()[i] = rng.normal();
    Eigen::MatrixXd direction = null_space * weights;
    direction *= 1e-3 * c.norm() / direction.norm();
    for (double sign : {1.0, -1.0}) {
      const PiecewisePolynomial perturbed = unstack(c + sign * direction, p);
      EXPECT_LT((qp.constraints * (c + sign * direction) - qp.rhs).norm(), 1e-8);
      EXPECT_GT(perturbed.snapCost(), cost) << "trial " << trial << " sign " << sign;
    }
  }
}

// 5. Time allocation and limits.
double pathLength(const Waypoints& w) {
  double length = 0.0;
  for (std::size_t i = 1; i < w.size(); ++i) length += (w[i] - w[i - 1]).norm();
  return length;
}

double sum(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s;
}

Waypoints zigzag() {
  return {{0.0, 0.0, 1.0}, {2.0, 1.5, 1.0}, {4.0, -1.5, 1.5}, {6.0, 1.5, 1.0}, {8.0, -1.5, 1.2}, {10.0, 0.0, 1.0}};
}

TEST(AllocateTimes, TrapezoidalProfileOverThePolyline) {
  const double v_max = 2.0;  // [m/s]
  const double a_max = 1.0;  // [m/s^2]
  // One long segment: accelerate 2 s over 2 m, cruise 16 m in 8 s, brake 2 s over 2 m.
  const Waypoints line{{0, 0, 0}, {20, 0, 0}};
  EXPECT_NEAR(sum(allocateTimes(line, v_max, a_max)), 20.0 / v_max + v_max / a_max, 1e-9);
  // Already at cruise speed: no acceleration phase.
  EXPECT_NEAR(sum(allocateTimes(line, v_max, a_max, v_max)), 20.0 / v_max + 0.5 * v_max / a_max, 1e-9);
  // Too short to reach v_max: a triangle up to sqrt(a L) = 1 m/s and back, 2 s.
  EXPECT_NEAR(sum(allocateTimes({{0, 0, 0}, {1, 0, 0}}, v_max, a_max)), 2.0, 1e-9);
  // Split into equal pieces: the middle ones are cruising at v_max, the ends carry the ramps.
  Waypoints split;
  for (int i = 0; i <= 10; ++i) split.emplace_back(2.0 * i, 0.0, 0.0);
  const std::vector<double> d = allocateTimes(split, v_max, a_max);
  ASSERT_EQ(d.size(), 10u);
  EXPECT_NEAR(sum(d), 12.0, 1e-9);
  EXPECT_NEAR(d.front(), 2.0, 1e-9);
  EXPECT_NEAR(d.back(), 2.0, 1e-9);
  for (std::size_t i = 1; i + 1 < d.size(); ++i) EXPECT_NEAR(d[i], 1.0, 1e-9);
  // Never faster than v_max over the whole path, never below min_duration.
  const Waypoints z = zigzag();
  for (double start_speed : {0.0, 1.0, 5.0}) {
    const std::vector<double> dz = allocateTimes(z, v_max, a_max, start_speed, 0.1);
    EXPECT_GE(sum(dz), pathLength(z) / v_max - 1e-9);
    for (double x : dz) EXPECT_GE(x, 0.1);
  }
  const Waypoints tiny{{0, 0, 0}, {1e-4, 0, 0}, {1, 0, 0}};
  EXPECT_GE(allocateTimes(tiny, v_max, a_max, 0.0, 0.25)[0], 0.25);
}

TEST(MinSnapWithinLimits, RespectsSpeedAndAccelerationOnAZigzag) {
  const Waypoints w = zigzag();
  struct Case {
    double v_max = 0.0;  // [m/s]
    double a_max = 0.0;  // [m/s^2]
    StartState start;
  };
  StartState moving;
  moving.velocity = {0.8, 0.5, 0.0};
  moving.acceleration = {0.3, 0.0, 0.1};
  for (const Case& c : {Case{1.5, 2.0, StartState{}}, Case{3.0, 1.0, StartState{}}, Case{2.0, 3.0, moving}}) {
    const PiecewisePolynomial poly = minSnapWithinLimits(w, c.start, 1.0, c.v_max, c.a_max);
    const double v = sampledMax(poly, 1);
    const double a = sampledMax(poly, 2);
    EXPECT_LE(v, 1.03 * c.v_max) << "v_max " << c.v_max;
    EXPECT_LE(a, 1.03 * c.a_max) << "a_max " << c.a_max;
    // Not stretched needlessly: one of the limits is nearly reached.
    EXPECT_GT(std::max(v / c.v_max, a / c.a_max), 0.9);
    const std::vector<double> knots = knotTimes(poly);
    for (std::size_t i = 0; i < w.size(); ++i) EXPECT_LT((poly.evaluate(knots[i]) - w[i]).norm(), 1e-6);
    EXPECT_LT((poly.evaluate(1.0, 1) - c.start.velocity).norm(), 1e-6);
  }
}

TEST(MinSnapWithinLimits, AStartFasterThanVMaxKeepsItsVelocityAndAMax) {
  // Stretching cannot slow down a fixed start velocity, so the start's speed becomes the speed bound; the
  // acceleration limit must still be met.
  StartState fast;
  fast.velocity = {4.0, 0.0, 0.0};  // [m/s], twice v_max
  const Waypoints w = zigzag();
  const PiecewisePolynomial poly = minSnapWithinLimits(w, fast, 0.0, 2.0, 2.0);
  EXPECT_LT((poly.evaluate(0.0, 1) - fast.velocity).norm(), 1e-6);
  EXPECT_LE(sampledMax(poly, 1), 1.03 * fast.velocity.norm());
  EXPECT_LE(sampledMax(poly, 2), 1.03 * 2.0);
}

// 6. Bad input.
TEST(MinSnap, RefusesEveryClassOfBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Problem good = sampleProblem();
  ASSERT_NO_THROW(minSnap(good.waypoints, good.durations, good.start, good.start_time));
  auto throws = [](const Problem& p) {
    EXPECT_THROW(minSnap(p.waypoints, p.durations, p.start, p.start_time), std::invalid_argument);
  };
  for (std::size_t count : {0u, 1u}) {
    Problem p = good;
    p.waypoints.resize(count);
    p.durations.clear();
    throws(p);
  }
  for (std::size_t i = 0; i < good.waypoints.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      for (double bad : {nan, inf, -inf}) {
        Problem p = good;
        p.waypoints[i][axis] = bad;
        throws(p);
      }
    }
  }
  for (std::size_t i = 1; i < good.waypoints.size(); ++i) {
    Problem p = good;
    p.waypoints[i] = p.waypoints[i - 1];
    throws(p);
  }
  for (std::size_t count : {0u, 3u, 5u}) {
    Problem p = good;
    p.durations.resize(count, 1.0);
    throws(p);
  }
  for (std::size_t i = 0; i < good.durations.size(); ++i) {
    for (double bad : {0.0, -1.0, nan, inf}) {
      Problem p = good;
      p.durations[i] = bad;
      throws(p);
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    for (double bad : {nan, inf}) {
      Problem p = good;
      p.start.velocity[axis] = bad;
      throws(p);
      p = good;
      p.start.acceleration[axis] = bad;
      throws(p);
    }
  }
  for (double bad : {nan, inf}) {
    Problem p = good;
    p.start_time = bad;
    throws(p);
  }
}

TEST(AllocateTimes, RefusesBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Waypoints w = zigzag();
  EXPECT_THROW(allocateTimes({w[0]}, 2.0, 2.0), std::invalid_argument);
  EXPECT_THROW(allocateTimes({w[0], w[0]}, 2.0, 2.0), std::invalid_argument);
  EXPECT_THROW(allocateTimes({w[0], {nan, 0.0, 0.0}}, 2.0, 2.0), std::invalid_argument);
  for (double bad : {0.0, -1.0, nan, std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(allocateTimes(w, bad, 2.0), std::invalid_argument);
    EXPECT_THROW(allocateTimes(w, 2.0, bad), std::invalid_argument);
    EXPECT_THROW(minSnapWithinLimits(w, StartState{}, 0.0, bad, 2.0), std::invalid_argument);
    EXPECT_THROW(minSnapWithinLimits(w, StartState{}, 0.0, 2.0, bad), std::invalid_argument);
  }
  EXPECT_THROW(allocateTimes(w, 2.0, 2.0, -1.0), std::invalid_argument);
  EXPECT_THROW(allocateTimes(w, 2.0, 2.0, nan), std::invalid_argument);
  EXPECT_THROW(allocateTimes(w, 2.0, 2.0, 0.0, -0.1), std::invalid_argument);
  EXPECT_THROW(minSnapWithinLimits({w[0]}, StartState{}, 0.0, 2.0, 2.0), std::invalid_argument);
}

TEST(PiecewisePolynomial, RefusesInconsistentConstruction) {
  const std::vector<Eigen::Matrix<double, 10, 3>> one(1, Eigen::Matrix<double, 10, 3>::Zero());
  EXPECT_NO_THROW(PiecewisePolynomial(0.0, {1.0}, one));
  EXPECT_THROW(PiecewisePolynomial(0.0, {1.0, 1.0}, one), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial(0.0, {0.0}, one), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial(std::numeric_limits<double>::quiet_NaN(), {1.0}, one), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial(0.0, {1.0}, one).evaluate(0.5, -1), std::invalid_argument);
  EXPECT_THROW(PiecewisePolynomial(0.0, {1.0}, one).maxSpeed(0), std::invalid_argument);
}

}  // namespace
}  // namespace swarm::back_end
