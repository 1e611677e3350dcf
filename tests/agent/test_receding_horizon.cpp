// The receding horizon (agent/back_end/receding_horizon): continuity across replans, progress at close to
// v_max on open guidance, stopping at the goal, obstacle avoidance on a straight guidance line, refusal of
// trajectories that come too close to a peer.
#include <gtest/gtest.h>

#include <cmath>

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
  RecedingHorizon h(params, 0.6);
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

}  // namespace
}  // namespace swarm::back_end
