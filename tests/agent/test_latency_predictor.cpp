// Loop-delay compensation: the controller flying the ODE quadrotor in-process with its loop delayed as over a
// network (the state reaches it `down` ticks late, its command reaches the vehicle `up` ticks later), with and
// without the predictor; how far ahead it looks for given stamps; and its model against ODE's physics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>

#include "common/control/controller.hpp"
#include "agent/control/latency_predictor.hpp"
#include "simulator/physics/physics_world.hpp"
#include "tests/agent/flight_fixtures.hpp"

namespace swarm::control {
namespace {

constexpr double kDt = 0.01;

using test::circle;
using test::oneVehicle;

struct Flight {
  double rms = 0.0;  // position error after the first 2 s [m]
  double max_tilt_deg = 0.0;
  bool finite = true;
};

struct Sample {  // what the world publishes at a tick
  sim::VehicleState state;
  double command_stamp = -1.0;
};

// 12 s on the 1.5 m/s circle at 100 Hz, physics at 400 Hz, with the loop delayed by down + up ticks.
// `payload` [kg] is added to the simulated vehicle only: neither the controller nor the predictor knows it.
Flight flyDelayed(int down, int up, bool predict, double payload = 0.0) {
  const Scenario sc = oneVehicle();
  Scenario heavier = sc;
  heavier.vehicle.mass += payload;
  sim::PhysicsWorld world(heavier);
  world.teleport(0, circle(0).position, Eigen::Quaterniond::Identity(), circle(0).velocity,
                 sc.vehicle.hoverRotorSpeed());
  world.setMode(0, VehicleMode::kFlying);
  CascadedController controller(ControllerParams(), sc.vehicle);
  LatencyPredictor predictor(sc.vehicle);
  std::map<int, Sample> published;                // by tick
  std::map<int, std::array<double, 4>> commands;  // by the tick they answer
  double applied_stamp = -1.0;
  Flight out;
  double sum2 = 0.0;
  int n = 0;
  for (int t = 0; t * kDt < 12.0; ++t) {
    published[t] = {world.state(0), applied_stamp};
    // The agent answers the tick it has just received: the world's tick t - down.
    const int j = t - down;
    if (j >= 0) {
      const Sample& seen = published[j];
      const sim::VehicleState& s = seen.state;
      ControlState state{s.position, s.velocity, s.orientation, s.angular_velocity};
      int lead = 0;
      if (predict) {
        state = predictor.predict(state, s.rotor_speed, j * kDt, seen.command_stamp, kDt);
        lead = LatencyPredictor::steps(j * kDt, seen.command_stamp, kDt);
      }
      // The reference where the vehicle will be when the command takes effect.
      commands[j] = controller.update(state, circle((j + lead) * kDt), kDt).rotor_speed;
      predictor.sent(j * kDt, commands[j]);
    }
    // The world applies what has arrived: the command answering tick t - down - up.
    const auto arrived = commands.find(t - down - up);
    if (arrived != commands.end()) {
      world.setRotorCommand(0, arrived->second);
      applied_stamp = arrived->first * kDt;
    }
    for (int k = 0; k < 4; ++k) world.step(kDt / 4);
    const sim::VehicleState s = world.state(0);
    if (!s.position.allFinite()) {
      out.finite = false;
      break;
    }
    const double tilt = std::acos(std::clamp((s.orientation * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
    out.max_tilt_deg = std::max(out.max_tilt_deg, tilt * 180.0 / M_PI);
    if (t * kDt >= 2.0) {
      sum2 += (s.position - circle((t + 1) * kDt).position).squaredNorm();
      ++n;
    }
  }
  out.rms = n > 0 ? std::sqrt(sum2 / n) : 1e9;
  std::printf("[ delayed ] down %d, up %d ticks, %s, payload %.2f kg: rms %.4f m, max tilt %.1f deg%s\n", down, up,
              predict ? "predicted" : "as measured", payload, out.rms, out.max_tilt_deg,
              out.finite ? "" : ", diverged");
  return out;
}

TEST(LatencyPredictor, LooksAheadOnlyOverTheDelayBeyondTheLoopsOwnTick) {
  EXPECT_EQ(LatencyPredictor::steps(1.00, 0.99, kDt), 0);  // lockstep: the previous tick's command
  EXPECT_EQ(LatencyPredictor::steps(1.00, 0.95, kDt), 4);  // 40 ms of loop delay beyond it
  EXPECT_EQ(LatencyPredictor::steps(1.00, -1.0, kDt), 0);  // no command applied yet
  EXPECT_EQ(LatencyPredictor::steps(1.0 + (LatencyPredictor::kMaxSteps + 1) * kDt, 1.0, kDt),
            LatencyPredictor::kMaxSteps);
  EXPECT_EQ(LatencyPredictor::steps(100.0, 1.0, kDt), 0);  // a broken loop, not a delay
  EXPECT_EQ(LatencyPredictor::steps(1.00, 1.00, kDt), 0);
}

TEST(LatencyPredictor, WithoutDelayTheStateIsUnchanged) {
  const Scenario sc = oneVehicle();
  LatencyPredictor p(sc.vehicle);
  ControlState s;
  s.position = Eigen::Vector3d(1, 2, 3);
  s.velocity = Eigen::Vector3d(0.5, 0, 0);
  const double w = sc.vehicle.hoverRotorSpeed();
  p.sent(0.99, {w, w, w, w});
  const ControlState out = p.predict(s, {w, w, w, w}, 1.00, 0.99, kDt);
  EXPECT_EQ(out.position, s.position);
  EXPECT_EQ(out.velocity, s.velocity);
}

// The model against ODE: the same vehicle under the same commands for 50 ms, from a tilted, turning state.
TEST(LatencyPredictor, ItsModelFollowsTheWorldsPhysicsOverFiftyMilliseconds) {
  const Scenario sc = oneVehicle();
  sim::PhysicsWorld world(sc);
  const double hover = sc.vehicle.hoverRotorSpeed();
  world.teleport(0, Eigen::Vector3d(0, 0, 3), Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX())),
                 Eigen::Vector3d(1.0, -0.5, 0.2), hover);
  world.setMode(0, VehicleMode::kFlying);
  LatencyPredictor p(sc.vehicle);
  const std::array<double, 4> before = {hover, hover, hover, hover};
  world.setRotorCommand(0, before);
  for (int k = 0; k < 4; ++k) world.step(kDt / 4);
  const sim::VehicleState start = world.state(0);  // after the step under the command stamped 0.00
  p.sent(0.00, before);
  for (int i = 1; i <= 5; ++i) {  // a roll and yaw manoeuvre, then more thrust
    const std::array<double, 4> c = {hover * (1.0 + 0.02 * i), hover * 1.05, hover * (1.0 - 0.02 * i), hover};
    p.sent(i * kDt, c);
  }
  const ControlState predicted = p.predict({start.position, start.velocity, start.orientation, start.angular_velocity},
                                           start.rotor_speed, 6 * kDt, 0.0, kDt);
  ASSERT_EQ(LatencyPredictor::steps(6 * kDt, 0.0, kDt), 5);
  for (int i = 1; i <= 5; ++i) {
    world.setRotorCommand(0, {hover * (1.0 + 0.02 * i), hover * 1.05, hover * (1.0 - 0.02 * i), hover});
    for (int k = 0; k < 4; ++k) world.step(kDt / 4);
  }
  const sim::VehicleState actual = world.state(0);
  const double moved = (actual.position - start.position).norm();
  std::printf("moved %.3f m; prediction off by %.4f m, %.4f m/s, %.3f deg, %.4f rad/s\n", moved,
              (predicted.position - actual.position).norm(), (predicted.velocity - actual.velocity).norm(),
              predicted.orientation.angularDistance(actual.orientation) * 180.0 / M_PI,
              (predicted.angular_velocity - actual.angular_velocity).norm());
  EXPECT_GT(moved, 0.04);
  EXPECT_LT((predicted.position - actual.position).norm(), 0.005);
  EXPECT_LT((predicted.velocity - actual.velocity).norm(), 0.02);
  EXPECT_LT(predicted.orientation.angularDistance(actual.orientation), 0.2 * M_PI / 180.0);
  EXPECT_LT((predicted.angular_velocity - actual.angular_velocity).norm(), 0.05);
}

// 20 ms each way: without the predictor the attitude loop shakes the vehicle off the circle; with it the circle
// is flown about as well as without any delay.
TEST(LatencyPredictor, KeepsTheControllerOnACircleWithTwentyMillisecondsEachWay) {
  const Flight undelayed = flyDelayed(0, 0, true);
  const Flight predicted = flyDelayed(2, 2, true);
  const Flight raw = flyDelayed(2, 2, false);
  ASSERT_TRUE(predicted.finite);
  EXPECT_LT(predicted.max_tilt_deg, 20.0);
  EXPECT_LT(predicted.rms, 2.0 * undelayed.rms + 0.01);
  EXPECT_TRUE(!raw.finite || raw.rms > 1.0) << "the delay is not one the controller needs help with";
  // A model that is off (150 g the predictor does not know of) still flies the circle.
  const Flight heavy = flyDelayed(2, 2, true, 0.15);
  ASSERT_TRUE(heavy.finite);
  EXPECT_LT(heavy.rms, 0.10);
}

TEST(LatencyPredictor, StillFliesWithFiftyMillisecondsEachWay) {
  const Flight predicted = flyDelayed(5, 5, true);
  ASSERT_TRUE(predicted.finite);
  EXPECT_LT(predicted.rms, 0.05);
  EXPECT_LT(predicted.max_tilt_deg, 25.0);
}

}  // namespace
}  // namespace swarm::control
