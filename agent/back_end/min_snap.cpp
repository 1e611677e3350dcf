#include "agent/back_end/min_snap.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace swarm::back_end {
namespace {

constexpr int kCoefficients = PiecewisePolynomial::kOrder;  // 10 per segment and axis
constexpr int kKnotDerivatives = kCoefficients / 2;         // derivatives 0..4 at each segment end
constexpr int kSnap = 4;                                    // the derivative whose square is integrated

using Coefficients = Eigen::Matrix<double, kCoefficients, 3>;
using Matrix10 = Eigen::Matrix<double, kCoefficients, kCoefficients>;
using Vector10 = Eigen::Matrix<double, kCoefficients, 1>;

void require(bool ok, const char* where, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(where) + ": " + what);
}

// j! / (j - k)!: the factor d^k/dtau^k brings down from tau^j (0 for k > j).
double fallingFactorial(int j, int k) {
  if (k > j) return 0.0;
  double r = 1.0;
  for (int q = 0; q < k; ++q) r *= static_cast<double>(j - q);
  return r;
}

// The matrices of a segment of unit duration; a segment of duration T is mapped onto them by substituting
// s = tau / T (see segmentHessian). Working on [0, 1] keeps these entries O(1..1e5) and leaves T only in
// diagonal scalings (T^k, T^-7), instead of raw Q(T) entries spanning T^1 .. T^11 for T in 0.1 .. 10 s.
struct UnitSegment {
  Matrix10 q;      // cost: integral_0^1 (d^4 p / ds^4)^2 ds = c~^T q c~ (the paper's eq. 4, T = 1)
  Matrix10 a_inv;  // c~ = a_inv * [d^k p/ds^k at s = 0, k = 0..4;  same at s = 1]
  Matrix10 h;      // a_inv^T q a_inv: the cost as a quadratic form in the end derivatives
};

UnitSegment makeUnitSegment() {
  UnitSegment u;
  u.q.setZero();
  for (int i = kSnap; i < kCoefficients; ++i) {
    for (int j = kSnap; j < kCoefficients; ++j) {
      u.q(i, j) = fallingFactorial(i, kSnap) * fallingFactorial(j, kSnap) / static_cast<double>(i + j - 2 * kSnap + 1);
    }
  }
  // Mapping matrix A (Richter et al. 2016) at T = 1: rows k = derivative k at s = 0, rows 5 + k at s = 1.
  Matrix10 a = Matrix10::Zero();
  for (int k = 0; k < kKnotDerivatives; ++k) {
    a(k, k) = fallingFactorial(k, k);
    for (int j = k; j < kCoefficients; ++j) a(kKnotDerivatives + k, j) = fallingFactorial(j, k);
  }
  u.a_inv = a.fullPivLu().inverse();
  u.h = u.a_inv.transpose() * u.q * u.a_inv;
  return u;
}

const UnitSegment& unitSegment() {
  static const UnitSegment kUnit = makeUnitSegment();
  return kUnit;
}

// diag(T^k) for the end derivatives k = 0..4 at both ends: d^k p/ds^k = T^k d^k p/dtau^k.
Vector10 derivativeScale(double duration) {
  Vector10 s;
  double power = 1.0;
  for (int k = 0; k < kKnotDerivatives; ++k) {
    s[k] = power;
    s[kKnotDerivatives + k] = power;
    power *= duration;
  }
  return s;
}

// diag(T^j), j = 0..9: the coefficients of p(tau) times it are those of p(s T), s in [0, 1].
Vector10 coefficientScale(double duration) {
  Vector10 s;
  double power = 1.0;
  for (int j = 0; j < kCoefficients; ++j) {
    s[j] = power;
    power *= duration;
  }
  return s;
}

// Cost of a segment of duration T as a quadratic form in its end derivatives d (in the time unit of T):
// integral_0^T (p'''')^2 dtau = T^-7 (S d)^T h (S d), S = diag(T^k), from p'''' = T^-4 d^4p/ds^4, dtau = T ds.
Matrix10 segmentHessian(double duration) {
  const Vector10 s = derivativeScale(duration);
  return std::pow(duration, -7.0) * (s.asDiagonal() * unitSegment().h * s.asDiagonal());
}

// The derivative-th derivative of one segment at local time tau [s] (Horner).
Eigen::Vector3d evaluateSegment(const Coefficients& c, double tau, int derivative) {
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int j = kCoefficients - 1; j >= derivative; --j) {
    out = out * tau + fallingFactorial(j, derivative) * c.row(j).transpose();
  }
  return out;
}

double segmentMaxNorm(double duration, const Coefficients& coefficients, int derivative, int samples_per_segment) {
  double best = 0.0;
  for (int s = 0; s <= samples_per_segment; ++s) {
    const double tau = duration * static_cast<double>(s) / static_cast<double>(samples_per_segment);
    best = std::max(best, evaluateSegment(coefficients, tau, derivative).norm());
  }
  return best;
}

double maxNorm(const std::vector<double>& durations, const std::vector<Coefficients>& coefficients, int derivative,
               int samples_per_segment) {
  require(samples_per_segment >= 1, "PiecewisePolynomial", "samples_per_segment must be >= 1");
  double best = 0.0;
  for (std::size_t i = 0; i < durations.size(); ++i) {
    best = std::max(best, segmentMaxNorm(durations[i], coefficients[i], derivative, samples_per_segment));
  }
  return best;
}

void validateWaypoints(const std::vector<Eigen::Vector3d>& waypoints, const char* where) {
  require(waypoints.size() >= 2, where, "needs at least 2 waypoints");
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    require(waypoints[i].allFinite(), where, "waypoints must be finite");
    // A zero-length segment has no meaningful duration and makes the time allocation degenerate.
    if (i > 0) require(waypoints[i] != waypoints[i - 1], where, "consecutive waypoints must differ");
  }
}

// Where each unique end derivative (knot k = 0..n, derivative r = 0..4) lives in the reordered vector
// [d_F; d_P] = C d of Richter et al. 2016: fixed are all positions, the start's velocity and acceleration and the
// whole end state; free are the interior knots' derivatives 1..4 and the start's jerk and snap. One unique
// variable per interior derivative is what C's duplication does in the paper: both adjacent segments see the
// same value, so the curve is continuous up to snap by construction.
struct DerivativeLayout {
  std::vector<Eigen::Index> index;  // per unique derivative 5k + r: its row in d_F or d_P
  std::vector<bool> fixed;
  Eigen::Index fixed_count = 0;
  Eigen::Index free_count = 0;
};

// Index of derivative r (0..4) at knot k (0..n) among the unique end derivatives.
std::size_t uniqueIndex(int knot, int r) {
  return static_cast<std::size_t>(kKnotDerivatives) * static_cast<std::size_t>(knot) + static_cast<std::size_t>(r);
}

DerivativeLayout makeLayout(int segments) {
  DerivativeLayout layout;
  const int unique = kKnotDerivatives * (segments + 1);
  layout.index.resize(static_cast<std::size_t>(unique));
  layout.fixed.resize(static_cast<std::size_t>(unique));
  for (int knot = 0; knot <= segments; ++knot) {
    for (int r = 0; r < kKnotDerivatives; ++r) {
      const bool is_fixed = r == 0 || (knot == 0 && r <= 2) || knot == segments;
      const std::size_t u = uniqueIndex(knot, r);
      layout.fixed[u] = is_fixed;
      layout.index[u] = is_fixed ? layout.fixed_count++ : layout.free_count++;
    }
  }
  return layout;
}

// The unique derivative seen by local row `local` (0..9, rows of A) of segment `segment`.
std::size_t uniqueDerivative(int segment, int local) {
  return uniqueIndex(segment + local / kKnotDerivatives, local % kKnotDerivatives);
}

// Trapezoidal speed profile along a path of `length` [m]: from v0 up at `accel` to v_peak, cruise, down at
// `decel` to rest at the end. timeAt(s) is the time [s] at which arc length s [m] is reached.
struct SpeedProfile {
  double length = 0.0;
  double v0 = 0.0;          // [m/s]
  double v_peak = 0.0;      // [m/s]
  double accel = 0.0;       // [m/s^2]
  double decel = 0.0;       // [m/s^2]
  double accel_end = 0.0;   // arc length where the cruise starts [m]
  double cruise_end = 0.0;  // arc length where the braking starts [m]
  double t_cruise_start = 0.0;
  double t_total = 0.0;

  double timeAt(double s) const {
    if (s <= accel_end) return (std::sqrt(v0 * v0 + 2.0 * accel * s) - v0) / accel;
    if (s <= cruise_end) return t_cruise_start + (s - accel_end) / v_peak;
    // Braking to rest: the remaining distance r is covered in sqrt(2 r / decel).
    return t_total - std::sqrt(2.0 * std::max(0.0, length - s) / decel);
  }
};

SpeedProfile makeSpeedProfile(double length, double start_speed, double v_max, double a_max) {
  SpeedProfile p;
  p.length = length;
  // A start faster than v_max is planned as if at v_max: the polynomial still starts at the true velocity and
  // minSnapWithinLimits does not chase a limit the start itself breaks.
  p.v0 = std::min(start_speed, v_max);
  p.accel = a_max;
  if (p.v0 * p.v0 >= 2.0 * a_max * length) {
    // Too fast to stop within the path at a_max: brake all the way, at the rate that stops exactly at the end.
    p.v_peak = p.v0;
    p.decel = p.v0 * p.v0 / (2.0 * length);
  } else {
    p.decel = a_max;
    // Triangle profile if v_max is not reached: (v_peak^2 - v0^2) / 2a + v_peak^2 / 2a = length.
    p.v_peak = std::min(v_max, std::sqrt(a_max * length + 0.5 * p.v0 * p.v0));
    p.accel_end = (p.v_peak * p.v_peak - p.v0 * p.v0) / (2.0 * a_max);
  }
  const double brake_length = p.v_peak * p.v_peak / (2.0 * p.decel);
  p.cruise_end = std::max(p.accel_end, length - brake_length);
  p.t_cruise_start = (p.v_peak - p.v0) / p.accel;
  p.t_total = p.t_cruise_start + (p.cruise_end - p.accel_end) / p.v_peak + p.v_peak / p.decel;
  return p;
}

}  // namespace

PiecewisePolynomial::PiecewisePolynomial(double start_time, std::vector<double> durations,
                                         std::vector<Eigen::Matrix<double, 10, 3>> coefficients)
    : start_time_(start_time), durations_(std::move(durations)), coefficients_(std::move(coefficients)) {
  const char* where = "PiecewisePolynomial";
  require(std::isfinite(start_time_), where, "start time must be finite");
  require(durations_.size() == coefficients_.size(), where, "needs one duration per coefficient block");
  segment_starts_.reserve(durations_.size());
  double t = start_time_;
  for (std::size_t i = 0; i < durations_.size(); ++i) {
    require(std::isfinite(durations_[i]) && durations_[i] > 0.0, where, "durations must be finite and > 0");
    require(coefficients_[i].allFinite(), where, "coefficients must be finite");
    segment_starts_.push_back(t);
    t += durations_[i];
  }
}

double PiecewisePolynomial::endTime() const {
  return empty() ? start_time_ : segment_starts_.back() + durations_.back();
}

Eigen::Vector3d PiecewisePolynomial::evaluate(double t, int derivative) const {
  require(derivative >= 0, "PiecewisePolynomial::evaluate", "derivative must be >= 0");
  if (empty()) return Eigen::Vector3d::Zero();
  if (std::isnan(t)) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (t < start_time_ || t > endTime()) {
    if (derivative > 0) return Eigen::Vector3d::Zero();
    return t < start_time_ ? evaluateSegment(coefficients_.front(), 0.0, 0)
                           : evaluateSegment(coefficients_.back(), durations_.back(), 0);
  }
  const auto after = std::upper_bound(segment_starts_.begin(), segment_starts_.end(), t);
  const auto segment = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, after - segment_starts_.begin() - 1));
  const double tau = std::min(t - segment_starts_[segment], durations_[segment]);
  return evaluateSegment(coefficients_[segment], tau, derivative);
}

double PiecewisePolynomial::snapCost() const {
  // Per segment T^-7 c~^T Q(1) c~ with c~_j = c_j T^j (the unit-duration form of c^T Q(T) c; same value,
  // without the T^(i+j-7) entries of Q(T)).
  const Matrix10& q = unitSegment().q;
  double cost = 0.0;
  for (std::size_t i = 0; i < durations_.size(); ++i) {
    const Coefficients scaled = coefficientScale(durations_[i]).asDiagonal() * coefficients_[i];
    cost += std::pow(durations_[i], -7.0) * (scaled.transpose() * q * scaled).trace();
  }
  return cost;
}

double PiecewisePolynomial::maxSpeed(int samples_per_segment) const {
  return maxNorm(durations_, coefficients_, 1, samples_per_segment);
}

double PiecewisePolynomial::segmentMax(int segment, int derivative, int samples_per_segment) const {
  require(segment >= 0 && segment < segments() && samples_per_segment >= 1, "PiecewisePolynomial",
          "segmentMax needs an existing segment and samples_per_segment >= 1");
  const auto i = static_cast<std::size_t>(segment);
  return segmentMaxNorm(durations_[i], coefficients_[i], derivative, samples_per_segment);
}

double PiecewisePolynomial::maxAcceleration(int samples_per_segment) const {
  return maxNorm(durations_, coefficients_, 2, samples_per_segment);
}

std::vector<double> allocateTimes(const std::vector<Eigen::Vector3d>& waypoints, double v_max, double a_max,
                                  double start_speed, double min_duration) {
  const char* where = "allocateTimes";
  validateWaypoints(waypoints, where);
  require(std::isfinite(v_max) && v_max > 0.0, where, "v_max must be finite and > 0");
  require(std::isfinite(a_max) && a_max > 0.0, where, "a_max must be finite and > 0");
  require(std::isfinite(start_speed) && start_speed >= 0.0, where, "start_speed must be finite and >= 0");
  require(std::isfinite(min_duration) && min_duration >= 0.0, where, "min_duration must be finite and >= 0");
  // One profile over the whole polyline, not one per segment: the vehicle does not stop at interior waypoints,
  // so an interior segment gets length / v_max and only the first and last ones pay for speeding up and
  // braking. Corners are ignored here; minSnapWithinLimits stretches the times if the curve needs more.
  std::vector<double> arc_length(waypoints.size(), 0.0);  // [m] at each waypoint
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    arc_length[i] = arc_length[i - 1] + (waypoints[i] - waypoints[i - 1]).norm();
  }
  const SpeedProfile profile = makeSpeedProfile(arc_length.back(), start_speed, v_max, a_max);
  std::vector<double> durations(waypoints.size() - 1);
  for (std::size_t i = 0; i < durations.size(); ++i) {
    durations[i] = std::max(min_duration, profile.timeAt(arc_length[i + 1]) - profile.timeAt(arc_length[i]));
  }
  return durations;
}

PiecewisePolynomial minSnap(const std::vector<Eigen::Vector3d>& waypoints, const std::vector<double>& durations,
                            const StartState& start, double start_time) {
  const char* where = "minSnap";
  validateWaypoints(waypoints, where);
  require(durations.size() + 1 == waypoints.size(), where, "needs one duration per segment");
  require(start.velocity.allFinite() && start.acceleration.allFinite(), where, "start state must be finite");
  require(std::isfinite(start_time), where, "start time must be finite");
  double total = 0.0;
  for (double d : durations) {
    require(std::isfinite(d) && d > 0.0, where, "durations must be finite and > 0");
    total += d;
  }
  const int segments = static_cast<int>(durations.size());

  // Time is measured in units of the mean duration t_ref while solving, so that derivatives of every order
  // are O(1) numbers and R's entries do not span T^-7 .. T^1 [s]. A derivative of order k in these units is
  // the physical one times t_ref^k.
  const double t_ref = total / segments;
  const DerivativeLayout layout = makeLayout(segments);

  // d_F, one column per axis; the end state's entries stay zero (at rest).
  Eigen::MatrixXd d_fixed = Eigen::MatrixXd::Zero(layout.fixed_count, 3);
  auto fix = [&](int knot, int r, const Eigen::Vector3d& value) {
    d_fixed.row(layout.index[uniqueIndex(knot, r)]) = value.transpose();
  };
  for (int knot = 0; knot <= segments; ++knot) fix(knot, 0, waypoints[static_cast<std::size_t>(knot)]);
  fix(0, 1, start.velocity * t_ref);
  fix(0, 2, start.acceleration * (t_ref * t_ref));

  // R = C A^-T Q A^-1 C^T (Richter et al. 2016). A^-T Q A^-1 is block diagonal (one segmentHessian per segment) and C^T
  // maps each segment's 10 end derivatives onto the unique ones, so R is assembled block by block; only the
  // free rows are needed: R_PP and R_PF (= R_FP^T).
  Eigen::MatrixXd r_pp = Eigen::MatrixXd::Zero(layout.free_count, layout.free_count);
  Eigen::MatrixXd r_pf = Eigen::MatrixXd::Zero(layout.free_count, layout.fixed_count);
  for (int i = 0; i < segments; ++i) {
    const Matrix10 h = segmentHessian(durations[static_cast<std::size_t>(i)] / t_ref);
    for (int a = 0; a < kCoefficients; ++a) {
      const std::size_t ua = uniqueDerivative(i, a);
      if (layout.fixed[ua]) continue;
      for (int b = 0; b < kCoefficients; ++b) {
        const std::size_t ub = uniqueDerivative(i, b);
        if (layout.fixed[ub]) {
          r_pf(layout.index[ua], layout.index[ub]) += h(a, b);
        } else {
          r_pp(layout.index[ua], layout.index[ub]) += h(a, b);
        }
      }
    }
  }

  // d_P* = -R_PP^-1 R_FP^T d_F (the unconstrained QP's optimum), the three axes as three right-hand sides. R_PP is
  // positive definite (a zero-cost perturbation would be cubic on the last segment with a zero end state, hence zero,
  // and so on backwards), so LDLT is the stable choice; it fails only for absurdly disparate durations.
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(r_pp);
  const Eigen::MatrixXd d_free = -ldlt.solve(r_pf * d_fixed);
  if (ldlt.info() != Eigen::Success || !d_free.allFinite()) {
    throw std::runtime_error("minSnap: the free-derivative system could not be solved (durations too disparate?)");
  }

  // Coefficients from the end derivatives, segment by segment: c~ = A(1)^-1 S d on s in [0, 1], then back to tau.
  std::vector<Coefficients> coefficients(static_cast<std::size_t>(segments));
  for (int i = 0; i < segments; ++i) {
    const double duration = durations[static_cast<std::size_t>(i)];
    const Vector10 scale = derivativeScale(duration / t_ref);
    Coefficients ends;
    for (int a = 0; a < kCoefficients; ++a) {
      const std::size_t u = uniqueDerivative(i, a);
      const Eigen::MatrixXd& values = layout.fixed[u] ? d_fixed : d_free;
      ends.row(a) = scale[a] * values.row(layout.index[u]);
    }
    coefficients[static_cast<std::size_t>(i)] =
        coefficientScale(duration).cwiseInverse().asDiagonal() * (unitSegment().a_inv * ends);
  }
  return PiecewisePolynomial(start_time, durations, std::move(coefficients));
}

PiecewisePolynomial minSnapWithinLimits(const std::vector<Eigen::Vector3d>& waypoints, const StartState& start,
                                        double start_time, double v_max, double a_max) {
  const char* where = "minSnapWithinLimits";
  require(std::isfinite(v_max) && v_max > 0.0, where, "v_max must be finite and > 0");
  require(std::isfinite(a_max) && a_max > 0.0, where, "a_max must be finite and > 0");
  require(start.velocity.allFinite() && start.acceleration.allFinite(), where, "start state must be finite");
  constexpr int kLocalRounds = 4;         // rounds that stretch only the segments over a limit
  constexpr int kMaxRounds = 12;          // solves at most; the last one is returned even if still too fast
  constexpr double kTolerance = 0.02;     // relative excess over a limit that is accepted
  constexpr double kMinStretch = 1.02;    // per round, so that every round makes progress
  constexpr int kSamplesPerSegment = 40;  // the peaks are smooth: sampling misses well under 1 % of them
  // Stretching time by k divides velocity by k and acceleration by k^2 except where the fixed start state
  // dominates; a start already beyond a limit cannot be fixed by stretching, so it raises that limit here
  // rather than making the loop stretch all rounds in vain.
  const double v_limit = std::max(v_max, start.velocity.norm());
  const double a_limit = std::max(a_max, start.acceleration.norm());
  std::vector<double> durations = allocateTimes(waypoints, v_max, a_max, start.velocity.norm());
  for (int round = 1;; ++round) {
    PiecewisePolynomial polynomial = minSnap(waypoints, durations, start, start_time);
    // First only the segments over a limit are stretched: a uniform stretch would let one corner (or the
    // final braking) slow the whole curve down. Neighbours interact, so if that has not converged after
    // kLocalRounds, every segment is stretched by the worst ratio (which always converges).
    bool within = true;
    double worst = 1.0;
    std::vector<double> stretch(durations.size(), 1.0);
    for (int i = 0; i < polynomial.segments(); ++i) {
      const double v_ratio = polynomial.segmentMax(i, 1, kSamplesPerSegment) / v_limit;
      const double a_ratio = polynomial.segmentMax(i, 2, kSamplesPerSegment) / a_limit;
      if (v_ratio <= 1.0 + kTolerance && a_ratio <= 1.0 + kTolerance) continue;
      within = false;
      stretch[static_cast<std::size_t>(i)] = std::max({v_ratio, std::sqrt(a_ratio), kMinStretch});
      worst = std::max(worst, stretch[static_cast<std::size_t>(i)]);
    }
    for (std::size_t i = 0; i < durations.size(); ++i) durations[i] *= round <= kLocalRounds ? stretch[i] : worst;
    if (within || round == kMaxRounds) return polynomial;
  }
}

}  // namespace swarm::back_end
