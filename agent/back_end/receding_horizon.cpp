#include "agent/back_end/receding_horizon.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

namespace swarm::back_end {
namespace {

constexpr int kOrder = 6;                // quintic
constexpr double kTrackingLimit = 1.0;   // farther than this from the reference: start over from the state [m]
constexpr double kSamePoint = 0.3;       // guidance points this close to the start are dropped [m]
constexpr double kSpeedTolerance = 1.3;  // a trajectory faster than this times v_max is refused
constexpr double kMaxStaleGrowth = 3.0;  // a silent peer's keep-out grows at most this much [m]
constexpr double kKeepOutSlack = 0.05;   // inside a peer's keep-out, a trajectory may come this much closer [m]
constexpr double kBrakeFraction = 0.5;   // braking without guidance uses this fraction of a_max
constexpr double kMinLead = 1.0;         // the guidance is re-joined at least this far ahead [m]
constexpr double kLeadTime = 1.0;        // ... or this many seconds ahead at the current speed [s]
// A min-snap curve through few far-apart waypoints is a slow bell (rest-to-rest over one 30 m segment peaks
// at ~2.5x its mean speed, so the limits stretch it to v_max / 2.5); waypoints at most this far apart keep it
// close to the path and near v_max.
constexpr double kPieceLength = 2.0;     // [m]
constexpr double kLookAhead = 25.0;      // guidance beyond this path length is left out (re-planned later) [m]
constexpr double kFrontierMargin = 0.5;  // the guidance ends this far before the first point not seen free [m]
constexpr double kFrontierStep = 0.1;    // ... found by sampling the guidance this finely [m]

OptimizerLimits limitsOf(const config::PlannerParams& p) {
  OptimizerLimits l;
  l.v_max = p.v_max;
  l.a_max = p.a_max;
  l.d_uav = p.d_uav;
  l.tau = p.tau;
  l.lambda_c = p.lambda_c;
  l.reciprocal = p.back_end == "proposed";
  return l;
}

// A point on a polyline: segment index and the point.
struct OnPath {
  std::size_t segment = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

OnPath closestOnPath(const std::vector<Eigen::Vector3d>& line, const Eigen::Vector3d& p) {
  OnPath best{0, line.front()};
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector3d ab = line[i + 1] - line[i];
    const double len2 = ab.squaredNorm();
    const double s = len2 > 0 ? std::clamp((p - line[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector3d q = line[i] + s * ab;
    if ((q - p).squaredNorm() < best_d) {
      best_d = (q - p).squaredNorm();
      best = {i, q};
    }
  }
  return best;
}

// `from` plus the guidance ahead of it: the closest point of the path advanced by `lead` along it (so the
// curve never turns back to a corner the vehicle has already cut), then the later corners; every leg in
// pieces of at most kPieceLength, up to kLookAhead of length.
std::vector<Eigen::Vector3d> waypointsFrom(const Eigen::Vector3d& from, const std::vector<Eigen::Vector3d>& guidance,
                                           double lead) {
  OnPath at = closestOnPath(guidance, from);
  std::vector<Eigen::Vector3d> corners;
  for (double left = lead;;) {
    const Eigen::Vector3d& next = guidance[at.segment + 1];
    const double d = (next - at.point).norm();
    if (d > left) {
      corners.push_back(at.point + (next - at.point) * (left / d));
      break;
    }
    left -= d;
    at = {at.segment + 1, next};
    if (at.segment + 1 >= guidance.size()) {
      corners.push_back(next);
      break;
    }
  }
  for (std::size_t i = at.segment + 1; i < guidance.size(); ++i) {
    if ((guidance[i] - corners.back()).norm() > 1e-6) corners.push_back(guidance[i]);
  }
  std::vector<Eigen::Vector3d> out{from};
  double length = 0.0;
  for (std::size_t i = 0; i < corners.size() && length < kLookAhead; ++i) {
    const bool last = i + 1 == corners.size();
    const Eigen::Vector3d a = out.back();
    const double d = (corners[i] - a).norm();
    // Corners too close to the previous point are dropped; the end is kept unless it is here.
    if (d < (last ? 0.05 : kSamePoint)) continue;
    const int pieces = static_cast<int>(std::ceil(d / kPieceLength));
    for (int k = 1; k <= pieces && length < kLookAhead; ++k) {
      out.push_back(a + (corners[i] - a) * (static_cast<double>(k) / pieces));
      length += d / pieces;
    }
  }
  return out;
}

// The polyline cut at path length `length` from its start. A last piece shorter than half of kPieceLength is
// left out (the polyline then ends at its previous point): a last leg much shorter than the others makes the
// min-snap solve ill-conditioned, and stretching it to the limits then slows the whole curve to a crawl.
std::vector<Eigen::Vector3d> cutAt(const std::vector<Eigen::Vector3d>& line, double length) {
  std::vector<Eigen::Vector3d> out{line.front()};
  for (std::size_t i = 1; i < line.size(); ++i) {
    const double d = (line[i] - out.back()).norm();
    if (d >= length) {
      if (length >= 0.5 * kPieceLength || out.size() == 1) {
        out.push_back(out.back() + (line[i] - out.back()) * (length / d));
      }
      break;
    }
    length -= d;
    out.push_back(line[i]);
  }
  return out;
}

// Path length along `line` to its first point that is not seen free; infinity when all of it is.
double frontierAlong(const std::vector<Eigen::Vector3d>& line,
                     const std::function<bool(const Eigen::Vector3d&)>& seen) {
  double along = 0.0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const double d = (line[i + 1] - line[i]).norm();
    for (double s = 0.0; s < d; s += kFrontierStep) {
      if (!seen(line[i] + (line[i + 1] - line[i]) * (s / d))) return along + s;
    }
    along += d;
  }
  return seen(line.back()) ? std::numeric_limits<double>::infinity() : along;
}

}  // namespace

double peerKeepOut(const config::BackEndParams& params, double position_sigma, double age) {
  return params.peer_margin + position_sigma +
         std::min(kMaxStaleGrowth, params.stale_growth * std::max(0.0, age - params.peer_timeout));
}

UniformBSpline hoverSpline(const Eigen::Vector3d& p, double time, double dt) {
  return UniformBSpline(std::vector<Eigen::Vector3d>(kOrder, p), kOrder, time, dt);
}

double requiredSeparation(const config::PlannerParams& params, const PeerTrajectory& peer) {
  return params.d_uav + params.optimizer.separation_margin +
         std::max(0.0, peer.extra_keep_out - params.optimizer.peer_margin);
}

double closestApproach(const UniformBSpline& own, const PeerTrajectory& peer, double from, double to) {
  double closest = std::numeric_limits<double>::infinity();
  for (double t = from; t <= to + 1e-9; t += 0.05) {
    closest = std::min(closest, (own.evaluate(t) - peer.spline.evaluate(t)).norm());
  }
  return closest;
}

RecedingHorizon::RecedingHorizon(const config::PlannerParams& params)
    : params_(params), optimizer_(params.optimizer, limitsOf(params)) {}

void RecedingHorizon::reset(double time, const Eigen::Vector3d& position, const Eigen::Vector3d& velocity) {
  // Control points on a line with spacing v*dt give constant velocity v; the degree-5 basis at a knot weighs
  // points j-2..j+2 symmetrically, so p(time) = position.
  const double dt = params_.knot_interval;
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < kOrder; ++j) points.push_back(position + (j - 2) * dt * velocity);
  trajectory_ = UniformBSpline(std::move(points), kOrder, time, dt);
}

// Why the optimised trajectory `o` (its horizon from `start`, the held segment ending at `t_c`, flown at
// `speed` there) must not be flown, or "" when it may: too close to an obstacle or a peer's keep-out, unable
// to stop in space seen free before the next replan takes effect, or too fast.
std::string RecedingHorizon::refusal(const OptimizationResult& o, const HorizonInput& in, double start, double t_c,
                                     double speed) const {
  const double dt = params_.knot_interval;
  if (in.distance && o.min_obstacle_distance < params_.optimizer.safe_clearance) {
    // Where: the closest sample, for the log.
    double worst = std::numeric_limits<double>::infinity(), when = start;
    for (double t = start; t <= o.spline.endTime(); t += 0.05) {
      const double d = in.distance(o.spline.evaluate(t), nullptr);
      if (d < worst) {
        worst = d;
        when = t;
      }
    }
    const Eigen::Vector3d at = o.spline.evaluate(when);
    char where[96];
    std::snprintf(where, sizeof where, " at [%.2f, %.2f, %.2f], %.2f s ahead", at.x(), at.y(), at.z(), when - in.time);
    return "the trajectory comes within " + std::to_string(o.min_obstacle_distance).substr(0, 4) +
           " m of an obstacle" + where;
  }
  // Each peer's keep-out (its margin, uncertainty and staleness) on top of the separation. Already inside a
  // keep-out (it grew, or a peer went down next to us), a trajectory may stay but not get closer: otherwise
  // every trajectory, the ones leaving too, would be refused. Never closer than d_uav + separation_margin.
  for (const PeerTrajectory& peer : params_.optimizer.peer_check ? in.peers : std::vector<PeerTrajectory>{}) {
    const double closest = closestApproach(o.spline, peer, in.time, o.spline.endTime());
    const double now = (o.spline.evaluate(in.time) - peer.spline.evaluate(in.time)).norm();
    const double floor = params_.d_uav + params_.optimizer.separation_margin;
    const double required = std::max(floor, std::min(requiredSeparation(params_, peer), now - kKeepOutSlack));
    if (closest < required) {
      return "the trajectory comes within " + std::to_string(closest).substr(0, 4) + " m of peer agent " +
             std::to_string(peer.id) + "'s";
    }
  }
  // Until the next replan can take effect (the slot after at most 1.5 periods, then its held segment), a
  // brake at a_max along the motion must end in space seen free.
  if (in.known_free) {
    const double until = std::min(o.spline.endTime(), in.time + 1.5 / params_.replan_rate_hz + dt);
    for (double t = in.time; t <= until; t += 0.05) {
      const Eigen::Vector3d p = o.spline.evaluate(t), v = o.spline.evaluate(t, 1);
      const Eigen::Vector3d stop = p + v * (v.norm() / (2.0 * params_.a_max));
      const int steps = static_cast<int>(std::ceil((stop - p).norm() / kFrontierStep));
      for (int k = 0; k <= steps; ++k) {
        const Eigen::Vector3d q = steps > 0 ? Eigen::Vector3d(p + (stop - p) * (static_cast<double>(k) / steps)) : p;
        if (!in.known_free(q)) {
          char where[96];
          std::snprintf(where, sizeof where, " (unseen at [%.2f, %.2f, %.2f], %.2f s ahead)", q.x(), q.y(), q.z(),
                        t - in.time);
          return std::string("the trajectory could not stop in space seen free") + where;
        }
      }
    }
  }
  double top = 0.0;
  for (double t = t_c; t <= o.spline.endTime(); t += 0.05) top = std::max(top, o.spline.evaluate(t, 1).norm());
  if (top > kSpeedTolerance * std::max(params_.v_max, speed)) {
    return "the trajectory is too fast (" + std::to_string(top).substr(0, 4) + " m/s)";
  }
  return "";
}

HorizonResult RecedingHorizon::replan(const HorizonInput& in) {
  HorizonResult r;
  if (trajectory_.empty() || (trajectory_.evaluate(in.time) - in.position).norm() > kTrackingLimit ||
      in.time > trajectory_.endTime()) {
    reset(in.time, in.position, in.velocity);
  }
  const double dt = params_.knot_interval;
  // 1. The execution horizon: the segment flown now, held.
  int segment = 0;
  double u = 0.0;
  trajectory_.locate(in.time, segment, u);
  const std::vector<Eigen::Vector3d>& old = trajectory_.controlPoints();
  std::vector<Eigen::Vector3d> points(old.begin() + segment, old.begin() + segment + kOrder);
  const double start = trajectory_.startTime() + segment * dt;
  const UniformBSpline held(points, kOrder, start, dt);
  const double t_c = held.endTime();
  const Eigen::Vector3d p_c = held.evaluate(t_c, 0);

  // 2. The min-snap guidance from where the held segment ends; without guidance, brake along the motion.
  StartState s;
  s.velocity = held.evaluate(t_c, 1);
  s.acceleration = held.evaluate(t_c, 2);
  const double speed = s.velocity.norm();
  // The stop point lies at least as far along the motion as the last held control point: short of it, the
  // optimiser would have to turn back to reach it.
  auto stopPoint = [&]() -> Eigen::Vector3d {
    if (speed < 1e-6) return p_c;
    const Eigen::Vector3d dir = s.velocity / speed;
    const double reach =
        std::max(speed * speed / (2.0 * kBrakeFraction * params_.a_max), (points.back() - p_c).dot(dir));
    return p_c + dir * reach;
  };
  std::vector<Eigen::Vector3d> waypoints{stopPoint()};
  if (in.guidance.size() >= 2) waypoints = waypointsFrom(p_c, in.guidance, std::max(kMinLead, speed * kLeadTime));
  // Rest before unknown space; too close to it to come to rest in front of it on the way: brake now.
  if (in.known_free && waypoints.size() >= 2) {
    const double frontier = frontierAlong(waypoints, in.known_free);
    if (std::isfinite(frontier)) {
      const double cut = frontier - kFrontierMargin;
      const double brake = speed * speed / (2.0 * kBrakeFraction * params_.a_max);
      waypoints = cut > std::max(brake, kSamePoint) ? cutAt(waypoints, cut) : std::vector<Eigen::Vector3d>{stopPoint()};
    }
  }
  const auto p0 = std::chrono::steady_clock::now();
  if (waypoints.size() >= 2) {
    try {
      r.polynomial = minSnapWithinLimits(waypoints, s, t_c, params_.v_max, params_.a_max);
      // An ill-conditioned solve (legs of very different lengths) is no guidance: brake instead.
      if (r.polynomial.maxSpeed() > 2.0 * std::max(params_.v_max, speed)) {
        r.detail = "the min-snap polynomial is unusable (" + std::to_string(r.polynomial.maxSpeed()) + " m/s)";
        r.polynomial = PiecewisePolynomial();
        waypoints = {stopPoint()};
      }
    } catch (const std::exception& e) {
      r.detail = std::string("no min-snap polynomial: ") + e.what();
      waypoints = {stopPoint()};  // no guidance: brake along the motion
    }
  }
  r.polynomial_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - p0).count();
  auto guide = [&](double t, int derivative) -> Eigen::Vector3d {
    if (!r.polynomial.empty()) return r.polynomial.evaluate(t, derivative);
    return derivative == 0 ? waypoints.back() : Eigen::Vector3d::Zero();  // stop there
  };

  // 3. The planning horizon, sampled from the polynomial (control point j is centred at start + (j-2) dt).
  const int total = params_.optimizer.horizon_segments + kOrder - 1;
  for (int j = kOrder; j < total; ++j) points.push_back(guide(start + (j - 2) * dt, 0));
  OptimizationProblem problem;
  problem.initial = UniformBSpline(points, kOrder, start, dt);
  problem.fixed = kOrder;
  problem.end_position = guide(problem.initial.endTime(), 0);
  problem.end_velocity = guide(problem.initial.endTime(), 1);
  problem.distance = in.distance;
  problem.peers = in.peers;
  r.optimization = optimizer_.optimize(problem);

  // 4. The checks.
  const OptimizationResult& o = r.optimization;
  if (std::string why = refusal(o, in, start, t_c, speed); !why.empty()) {
    r.detail = std::move(why);
    return r;
  }
  trajectory_ = o.spline;
  r.safe = true;
  if (r.detail.empty()) r.detail = o.message;
  return r;
}

}  // namespace swarm::back_end
