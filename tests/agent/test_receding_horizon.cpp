// The receding horizon (agent/back_end/receding_horizon): continuity across replans (also at replan times off
// the knots), progress at close to v_max on open guidance, stopping at the goal, obstacle avoidance on a
// straight guidance line, refusal of trajectories that come too close to a peer or an obstacle (the old
// trajectory stays), braking without guidance, reset(), and the stale peer's keep-out.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "agent/back_end/receding_horizon.hpp"

namespace swarm::back_end {
namespace {

// Flies the horizon with perfect tracking for `duration` seconds, replanning at 2 Hz.
struct Flight {
  double mean_speed = 0.0, max_speed = 0.0, min_distance = 1e9, max_jump = 0.0;
  Eigen::Vector3d end = Eigen::Vector3d::Zero();
  int refused = 0;
};

Flight fly(RecedingHorizon& h, const std::vector<Eigen::Vector3d>& guidance, const DistanceFunction& distance,
           double duration, const std::vector<PeerTrajectory>& peers = {}) {
  Flight f;
  h.reset(0.0, guidance.front(), Eigen::Vector3d::Zero());
  double travelled = 0.0;
  Eigen::Vector3d last = guidance.front();
  for (double t = 0.0; t < duration; t += 0.5) {
    HorizonInput in;
    in.time = t;
    in.position = h.trajectory().evaluate(t);
    in.velocity = h.trajectory().evaluate(t, 1);
    in.guidance = guidance;
    in.distance = distance;
    in.peers = peers;
    const UniformBSpline before = h.trajectory();
    const HorizonResult r = h.replan(in);
    if (!r.safe) ++f.refused;
    for (int d = 0; d <= 2; ++d) {
      f.max_jump = std::max(f.max_jump, (before.evaluate(t, d) - h.trajectory().evaluate(t, d)).norm());
    }
    for (double s = t; s < t + 0.5; s += 0.01) {
      const Eigen::Vector3d p = h.trajectory().evaluate(s);
      travelled += (p - last).norm();
      last = p;
      f.max_speed = std::max(f.max_speed, h.trajectory().evaluate(s, 1).norm());
      if (distance) f.min_distance = std::min(f.min_distance, distance(p, nullptr));
    }
  }
  f.mean_speed = travelled / duration;
  f.end = last;
  return f;
}

TEST(RecedingHorizon, OpenLineFliesNearVmaxContinuouslyAndStopsAtTheGoal) {
  config::PlannerParams params;
  RecedingHorizon h(params);
  const std::vector<Eigen::Vector3d> line{{0, 0, 1}, {30, 0, 1}};
  const Flight f = fly(h, line, {}, 30.0);
  EXPECT_EQ(f.refused, 0);
  EXPECT_LT(f.max_jump, 1e-6);
  EXPECT_LT(f.max_speed, 1.1 * params.v_max);
  EXPECT_LT((f.end - line.back()).norm(), 0.2);
  // 30 m at 1.5 m/s is 20 s plus accelerating and braking.
  const Flight g = fly(h, line, {}, 20.0);
  EXPECT_GT(g.mean_speed, 0.8 * params.v_max) << "mean speed over the first 20 s";
}

// The optimiser's evaluation count decides, never the clock (max_time_ms is a wall-time cap).
config::PlannerParams deterministic() {
  config::PlannerParams p;
  p.optimizer.max_time_ms = 1e4;
  return p;
}

// What perfect tracking flies between replans: samples of the trajectory in force, every 0.01 s.
struct Track {
  std::vector<double> time;
  std::vector<Eigen::Vector3d> position, velocity;
  int replans = 0, refused = 0;
  std::string last_refusal;
  double max_jump = 0.0;  // largest change of position, velocity, acceleration at a replan time
};

// Replans every `period` seconds from `t0` until `t0 + duration` with perfect tracking (the vehicle is where the
// trajectory says); `setup` fills in the guidance, distance and peers of each replan.
Track flyTracked(RecedingHorizon& h, double t0, double duration, double period,
                 const std::function<void(HorizonInput&)>& setup) {
  Track tr;
  const int n = static_cast<int>(std::ceil(duration / period - 1e-9));
  for (int k = 0; k < n; ++k) {
    const double t = t0 + k * period;
    HorizonInput in;
    in.time = t;
    in.position = h.trajectory().evaluate(t);
    in.velocity = h.trajectory().evaluate(t, 1);
    setup(in);
    const UniformBSpline before = h.trajectory();
    const HorizonResult r = h.replan(in);
    ++tr.replans;
    if (!r.safe) {
      ++tr.refused;
      tr.last_refusal = r.detail;
    }
    for (int d = 0; d <= 2; ++d) {
      tr.max_jump = std::max(tr.max_jump, (before.evaluate(t, d) - h.trajectory().evaluate(t, d)).norm());
    }
    for (double s = t; s < t + period - 1e-9; s += 0.01) {
      tr.time.push_back(s);
      tr.position.push_back(h.trajectory().evaluate(s));
      tr.velocity.push_back(h.trajectory().evaluate(s, 1));
    }
  }
  return tr;
}

// The brief's pillar: a vertical cylinder of radius 0.5 m at (10, 0.2), and the floor z = 0; the smaller of the
// two distances, with its analytic gradient.
constexpr double kPillarX = 10.0, kPillarY = 0.2, kPillarRadius = 0.5;

double pillarSurface(const Eigen::Vector3d& p) {
  return std::hypot(p.x() - kPillarX, p.y() - kPillarY) - kPillarRadius;
}

double pillarAndFloor(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) {
  const Eigen::Vector2d r(p.x() - kPillarX, p.y() - kPillarY);
  const double rho = r.norm();
  const double to_pillar = rho - kPillarRadius;
  if (p.z() <= to_pillar || rho < 1e-12) {
    if (gradient) *gradient = Eigen::Vector3d::UnitZ();
    return p.z();
  }
  if (gradient) *gradient = Eigen::Vector3d(r.x() / rho, r.y() / rho, 0.0);
  return to_pillar;
}

TEST(RecedingHorizon, PillarDistanceGradientMatchesFiniteDifferences) {
  // The test's own distance function first: a wrong gradient would make the avoidance test meaningless.
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(8.7, -0.4, 1.0), Eigen::Vector3d(10.3, 1.5, 2.5), Eigen::Vector3d(11.0, 0.0, 0.2)}) {
    Eigen::Vector3d g;
    pillarAndFloor(p, &g);
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d e = 1e-6 * Eigen::Vector3d::Unit(a);
      EXPECT_NEAR((pillarAndFloor(p + e, nullptr) - pillarAndFloor(p - e, nullptr)) / 2e-6, g[a], 1e-6);
    }
  }
}

TEST(RecedingHorizon, ReplansAtTimesOffTheKnotsKeepPositionVelocityAndAccelerationContinuous) {
  const config::PlannerParams params = deterministic();
  RecedingHorizon h(params);
  // A corner that also climbs, so the guidance changes while the vehicle flies.
  const std::vector<Eigen::Vector3d> path{{0, 0, 1}, {8, 0, 1}, {8, 8, 2}};
  h.reset(0.0, path.front(), Eigen::Vector3d::Zero());
  int refused = 0, off_knot = 0;
  for (int k = 0; k * 0.37 < 16.0; ++k) {
    const double t = 0.37 * k;
    const double phase = std::fmod(t - h.trajectory().startTime(), params.knot_interval);
    if (phase > 1e-3 && phase < params.knot_interval - 1e-3) ++off_knot;
    HorizonInput in;
    in.time = t;
    in.position = h.trajectory().evaluate(t);
    in.velocity = h.trajectory().evaluate(t, 1);
    in.guidance = path;
    const UniformBSpline before = h.trajectory();
    const HorizonResult r = h.replan(in);
    if (!r.safe) ++refused;
    // The held segment also carries jerk and snap over unchanged (the header promises them too).
    for (int d = 0; d <= 4; ++d) {
      EXPECT_LT((before.evaluate(t, d) - h.trajectory().evaluate(t, d)).norm(), 1e-9)
          << "t = " << t << " s, derivative " << d;
    }
  }
  EXPECT_EQ(refused, 0) << "every replan must replace the trajectory, or continuity is trivial";
  EXPECT_GT(off_knot, 30) << "the replan times must fall between knots";
  EXPECT_LT((h.trajectory().evaluate(16.0) - path.back()).norm(), 0.3);
}

TEST(RecedingHorizon, AvoidsAPillarOnTheGuidanceLineAndReachesTheGoal) {
  const config::PlannerParams params = deterministic();
  RecedingHorizon h(params);
  const std::vector<Eigen::Vector3d> line{{0, 0, 1}, {20, 0, 1}};
  ASSERT_LT(pillarSurface({kPillarX, 0.0, 1.0}), 0.0) << "the guidance line must pass through the pillar";
  h.reset(0.0, line.front(), Eigen::Vector3d::Zero());
  const Track tr = flyTracked(h, 0.0, 25.0, 0.5, [&](HorizonInput& in) {
    in.guidance = line;
    in.distance = pillarAndFloor;
  });
  double closest = 1e9, lowest = 1e9;
  for (const Eigen::Vector3d& p : tr.position) {
    closest = std::min(closest, pillarSurface(p));
    lowest = std::min(lowest, p.z());
  }
  EXPECT_EQ(tr.refused, 0) << tr.last_refusal;
  EXPECT_GT(closest, params.optimizer.safe_clearance) << "closest approach to the pillar's surface";
  EXPECT_GT(lowest, params.optimizer.safe_clearance) << "closest approach to the floor";
  EXPECT_LT(tr.max_jump, 1e-6);
  EXPECT_LT((tr.position.back() - line.back()).norm(), 0.3);
}

// Cruises along +x at about v_max (3 s of replans at 2 Hz on a long line) with perfect tracking.
void cruise(RecedingHorizon& h, double duration) {
  const std::vector<Eigen::Vector3d> line{{0, 0, 1}, {100, 0, 1}};
  h.reset(0.0, line.front(), Eigen::Vector3d::Zero());
  flyTracked(h, 0.0, duration, 0.5, [&](HorizonInput& in) { in.guidance = line; });
}

TEST(RecedingHorizon, ARefusedReplanKeepsTheOldTrajectory) {
  const config::PlannerParams params = deterministic();
  // Two ways to be refused: a peer parked on the segment the vehicle is committed to, and a distance field
  // that is negative everywhere ahead of the vehicle.
  for (int variant = 0; variant < 2; ++variant) {
    RecedingHorizon h(params);
    cruise(h, 3.0);
    const double t = 3.2;  // between knots
    ASSERT_GT(h.trajectory().evaluate(t, 1).x(), 1.0) << "the vehicle must be cruising";
    HorizonInput in;
    in.time = t;
    in.position = h.trajectory().evaluate(t);
    in.velocity = h.trajectory().evaluate(t, 1);
    in.guidance = {{0, 0, 1}, {100, 0, 1}};
    if (variant == 0) {
      // The held segment ends at t_c; a static peer sits where the vehicle will be then, at all times.
      int segment = 0;
      double u = 0.0;
      h.trajectory().locate(t, segment, u);
      const double t_c = h.trajectory().startTime() + (segment + 1) * params.knot_interval;
      PeerTrajectory peer;
      peer.id = 7;
      peer.spline =
          UniformBSpline(std::vector<Eigen::Vector3d>(6, h.trajectory().evaluate(t_c)), 6, 0.0, params.knot_interval);
      in.peers = {peer};
    } else {
      const double wall = in.position.x() + 0.1;
      in.distance = [wall](const Eigen::Vector3d& p, Eigen::Vector3d* g) {
        if (g) *g = Eigen::Vector3d(-1, 0, 0);
        return wall - p.x();
      };
    }
    const UniformBSpline before = h.trajectory();
    const HorizonResult r = h.replan(in);
    EXPECT_FALSE(r.safe) << "variant " << variant;
    EXPECT_NE(r.detail.find(variant == 0 ? "peer" : "obstacle"), std::string::npos) << r.detail;
    EXPECT_EQ(h.trajectory().controlPoints(), before.controlPoints()) << "variant " << variant;
    EXPECT_EQ(h.trajectory().startTime(), before.startTime());
    EXPECT_EQ(h.trajectory().knotInterval(), before.knotInterval());
    EXPECT_EQ(h.trajectory().order(), before.order());
  }
}

// Unknown space is never a hazard (FASTER's rule): the lidar has seen free only x < 8 m of a straight line
// flown at v_max. The vehicle slows down and comes to rest before x = 8 m, and at every replan braking from
// any state it is committed to until the next one ends short of the unseen space. Without the rule it flies
// on through. Once the rest has been seen, it goes on.
TEST(RecedingHorizon, NeverCommitsToATrajectoryThatCannotStopInSpaceSeenFree) {
  const config::PlannerParams params;
  const std::vector<Eigen::Vector3d> line{{0, 0, 1}, {30, 0, 1}};
  const double frontier = 8.0;
  auto seen = [&](const Eigen::Vector3d& p) { return p.x() < frontier; };
  for (bool rule : {true, false}) {
    RecedingHorizon h(params);
    h.reset(0.0, line.front(), Eigen::Vector3d::Zero());
    double farthest = 0.0, farthest_stop = 0.0, top = 0.0;
    for (double t = 0.0; t < 14.0; t += 0.5) {
      HorizonInput in;
      in.time = t;
      in.position = h.trajectory().evaluate(t);
      in.velocity = h.trajectory().evaluate(t, 1);
      in.guidance = line;
      if (rule) in.known_free = seen;
      h.replan(in);
      for (double s = t; s <= t + 1.5 * 0.5 + params.knot_interval; s += 0.05) {
        const Eigen::Vector3d p = h.trajectory().evaluate(s), v = h.trajectory().evaluate(s, 1);
        farthest_stop = std::max(farthest_stop, (p + v * (v.norm() / (2.0 * params.a_max))).x());
      }
      for (double s = t; s < t + 0.5; s += 0.01) {
        farthest = std::max(farthest, h.trajectory().evaluate(s).x());
        top = std::max(top, h.trajectory().evaluate(s, 1).norm());
      }
    }
    if (rule) {
      EXPECT_LT(farthest_stop, frontier) << "a committed brake ends in unseen space";
      EXPECT_LT(farthest, frontier - 0.3);
      EXPECT_GT(farthest, frontier - 2.0) << "it stops in front of the unseen space, not far short of it";
      EXPECT_GT(top, 0.9 * params.v_max) << "on the way it flies at v_max";
      EXPECT_LT(h.trajectory().evaluate(14.0, 1).norm(), 0.05) << "at rest";
    } else {
      EXPECT_GT(farthest, frontier + 5.0) << "without the rule the vehicle flies into the unseen space";
    }
  }
  // The rest of the line seen free: it flies on from rest.
  RecedingHorizon h(params);
  h.reset(0.0, line.front(), Eigen::Vector3d::Zero());
  double t = 0.0;
  for (; t < 14.0; t += 0.5) {
    HorizonInput in;
    in.time = t;
    in.position = h.trajectory().evaluate(t);
    in.velocity = h.trajectory().evaluate(t, 1);
    in.guidance = line;
    in.known_free =
        t < 10.0 ? std::function<bool(const Eigen::Vector3d&)>(seen) : [](const Eigen::Vector3d&) { return true; };
    h.replan(in);
  }
  EXPECT_GT(h.trajectory().evaluate(t).x(), frontier + 2.0);
}

TEST(RecedingHorizon, WithoutGuidanceItBrakesToRestWithoutTurningBack) {
  const config::PlannerParams params = deterministic();
  for (int variant = 0; variant < 2; ++variant) {  // guidance {} and {position}
    RecedingHorizon h(params);
    cruise(h, 6.0);
    const double t0 = 6.0;
    ASSERT_GT(h.trajectory().evaluate(t0, 1).norm(), 0.85 * params.v_max) << "the vehicle must be cruising";
    const Track tr = flyTracked(h, t0, 6.0, 0.5, [&](HorizonInput& in) {
      in.guidance.clear();
      if (variant == 1) in.guidance = {in.position};
    });
    EXPECT_EQ(tr.refused, 0) << tr.last_refusal;
    EXPECT_LT(tr.max_jump, 1e-6);
    double furthest = -1e9, back = 0.0, late_speed = 0.0, late_sideways = 0.0;
    for (std::size_t i = 0; i < tr.time.size(); ++i) {
      furthest = std::max(furthest, tr.position[i].x());
      back = std::max(back, furthest - tr.position[i].x());
      if (tr.time[i] >= t0 + 3.0) late_speed = std::max(late_speed, tr.velocity[i].norm());
      late_sideways = std::max(late_sideways, std::abs(tr.position[i].y()) + std::abs(tr.position[i].z() - 1.0));
    }
    EXPECT_LT(late_speed, 0.05) << "variant " << variant << ": at rest 3 s after the guidance went";
    EXPECT_LT(back, 0.05) << "variant " << variant << ": how far x came back from its furthest";
    EXPECT_LT(late_sideways, 0.05) << "variant " << variant << ": braking stays on the line of motion";
  }
}

TEST(RecedingHorizon, ResetStartsAtTheGivenState) {
  const config::PlannerParams params = deterministic();
  RecedingHorizon h(params);
  EXPECT_FALSE(h.hasTrajectory());
  const Eigen::Vector3d p(1.0, -2.0, 3.0), v(0.5, -1.0, 0.2);
  h.reset(3.3, p, v);
  ASSERT_TRUE(h.hasTrajectory());
  EXPECT_DOUBLE_EQ(h.trajectory().startTime(), 3.3);
  EXPECT_LT((h.trajectory().evaluate(3.3) - p).norm(), 1e-12);
  EXPECT_LT((h.trajectory().evaluate(3.3, 1) - v).norm(), 1e-12);
  EXPECT_LT(h.trajectory().evaluate(3.3, 2).norm(), 1e-9);
  // Constant velocity along the segment it spans.
  const double mid = 3.3 + 0.5 * params.knot_interval;
  EXPECT_LT((h.trajectory().evaluate(mid) - (p + 0.5 * params.knot_interval * v)).norm(), 1e-12);
  EXPECT_LT((h.trajectory().evaluate(mid, 1) - v).norm(), 1e-12);

  // A second reset replaces the first; a replan from it continues from that state.
  const Eigen::Vector3d q(5.0, 5.0, 1.0);
  h.reset(7.0, q, Eigen::Vector3d::Zero());
  EXPECT_LT((h.trajectory().evaluate(7.0) - q).norm(), 1e-12);
  EXPECT_LT(h.trajectory().evaluate(7.0, 1).norm(), 1e-12);
  HorizonInput in;
  in.time = 7.0;
  in.position = q;
  in.guidance = {q, {10, 5, 1}};
  const HorizonResult r = h.replan(in);
  EXPECT_TRUE(r.safe) << r.detail;
  EXPECT_LT((h.trajectory().evaluate(7.0) - q).norm(), 1e-9);
  EXPECT_LT(h.trajectory().evaluate(7.0, 1).norm(), 1e-9);
  EXPECT_GT(h.trajectory().evaluate(h.trajectory().endTime()).x(), q.x() + 0.5) << "and it heads along the guidance";
}

TEST(RecedingHorizon, PeerKeepOutGrowsOnlyAfterTheTimeoutAndIsCapped) {
  config::BackEndParams p;
  p.peer_timeout = 1.0;
  p.stale_growth = 0.5;
  // The fixed margin is part of every keep-out; without it the rest is sigma plus the capped growth.
  EXPECT_NEAR(peerKeepOut(p, 0.0, 0.0), p.peer_margin, 1e-12);
  p.peer_margin = 0.0;
  const double sigma = 0.2;
  for (double age : {-1.0, 0.0, 0.5, 1.0}) EXPECT_DOUBLE_EQ(peerKeepOut(p, sigma, age), sigma) << "age " << age;
  EXPECT_NEAR(peerKeepOut(p, sigma, 2.0), sigma + 0.5, 1e-12);
  EXPECT_NEAR(peerKeepOut(p, sigma, 3.0), sigma + 1.0, 1e-12);
  EXPECT_NEAR(peerKeepOut(p, sigma, 100.0), sigma + 3.0, 1e-12);
  EXPECT_NEAR(peerKeepOut(p, sigma, 1e3), sigma + 3.0, 1e-12);  // what AgentPlanner gives a peer the world dropped
  double last = 0.0;
  for (double age = 0.0; age < 20.0; age += 0.05) {
    const double k = peerKeepOut(p, sigma, age);
    EXPECT_GE(k, last - 1e-12) << "age " << age;
    EXPECT_LE(k, sigma + 3.0 + 1e-12) << "age " << age;
    last = k;
  }
  // Other settings: the timeout and the growth rate come from the parameters.
  p.peer_timeout = 2.5;
  p.stale_growth = 2.0;
  EXPECT_DOUBLE_EQ(peerKeepOut(p, 0.0, 2.5), 0.0);
  EXPECT_NEAR(peerKeepOut(p, 0.0, 3.0), 1.0, 1e-12);
  EXPECT_NEAR(peerKeepOut(p, 0.0, 5.0), 3.0, 1e-12);  // 5 m uncapped
  p.stale_growth = 0.0;
  EXPECT_DOUBLE_EQ(peerKeepOut(p, 0.4, 50.0), 0.4);  // no growth configured
}

}  // namespace
}  // namespace swarm::back_end
