// The ODE world against physics: free fall, hover thrust, rotor model and layout, motor lag; contact
// episodes counted once; failsafe; the ground rule.
#include <gtest/gtest.h>

#include <cmath>

#include "common/math/rotor_layout.hpp"
#include "simulator/physics/physics_world.hpp"
#include "simulator/sim/world_sim.hpp"

namespace swarm::sim {
namespace {

Scenario emptyScenario(int agents = 1) {
  Scenario sc;
  sc.name = "test";
  sc.bounds.min = Eigen::Vector3d(-50, -50, 0);
  sc.bounds.max = Eigen::Vector3d(50, 50, 20);
  for (int i = 0; i < agents; ++i) {
    AgentSpec a;
    a.id = static_cast<std::uint32_t>(i + 1);
    a.start = Eigen::Vector3d(0, 4.0 * i, 1);
    a.goal = Eigen::Vector3d(10, 4.0 * i, 1);
    sc.agents.push_back(a);
  }
  return sc;
}

constexpr double kDt = 1.0 / 400.0;

VehicleCommand rotors(const std::array<double, 4>& w, bool armed) {
  VehicleCommand c;
  c.rotor_speed = w;
  c.armed = armed;
  return c;
}

TEST(Physics, FreeFallMatchesGravity) {
  Scenario sc = emptyScenario();
  sc.vehicle.linear_drag = 0.0;
  PhysicsWorld w(sc);
  w.teleport(0, {0, 0, 15}, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0);
  w.setMode(0, VehicleMode::kFlying);
  const int steps = 400;  // 1 s
  for (int i = 0; i < steps; ++i) w.step(kDt);
  const VehicleState s = w.state(0);
  const double t = steps * kDt;
  // ODE integrates semi-implicitly: velocity is exact under constant force, position is off by g t dt / 2.
  EXPECT_NEAR(s.velocity.z(), -sc.vehicle.gravity * t, 1e-9);
  EXPECT_NEAR(s.position.z(), 15 - 0.5 * sc.vehicle.gravity * t * t, 0.5 * sc.vehicle.gravity * t * kDt + 1e-9);
  EXPECT_NEAR(s.acceleration.z(), -sc.vehicle.gravity, 1e-6);
  EXPECT_NEAR(s.position.x(), 0.0, 1e-12);
}

TEST(Physics, HoverRotorSpeedHoldsTheVehicleStill) {
  const Scenario sc = emptyScenario();
  PhysicsWorld w(sc);
  const double hover = sc.vehicle.hoverRotorSpeed();
  w.teleport(0, {0, 0, 5}, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), hover);
  w.setMode(0, VehicleMode::kFlying);
  w.setRotorCommand(0, {hover, hover, hover, hover});
  for (int i = 0; i < 2000; ++i) w.step(kDt);  // 5 s
  const VehicleState s = w.state(0);
  EXPECT_NEAR(s.position.z(), 5.0, 1e-6);
  EXPECT_LT(s.velocity.norm(), 1e-6);
  EXPECT_LT(s.angular_velocity.norm(), 1e-9);
}

TEST(Physics, ExtraThrustAcceleratesAsNewtonSays) {
  Scenario sc = emptyScenario();
  sc.vehicle.linear_drag = 0.0;
  PhysicsWorld w(sc);
  const double omega = 800.0;
  w.teleport(0, {0, 0, 5}, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), omega);
  w.setMode(0, VehicleMode::kFlying);
  w.setRotorCommand(0, {omega, omega, omega, omega});
  for (int i = 0; i < 40; ++i) w.step(kDt);
  const double expected = 4 * sc.vehicle.thrust_coefficient * omega * omega / sc.vehicle.mass - sc.vehicle.gravity;
  EXPECT_NEAR(w.state(0).acceleration.z(), expected, 1e-6);
}

TEST(Physics, RotorLayoutGivesTheDocumentedTorques) {
  const Scenario sc = emptyScenario();
  const config::VehicleParams& v = sc.vehicle;
  const double hover = v.hoverRotorSpeed();
  struct Case {
    std::array<double, 4> delta;  // added to hover on each rotor
    Eigen::Vector3d sign;         // expected sign of body angular acceleration
  };
  const Case cases[] = {
      {{+20, +20, -20, -20}, {+1, 0, 0}},  // left rotors faster: roll right-side down (+x)
      {{-20, +20, +20, -20}, {0, +1, 0}},  // rear rotors faster: pitch nose down (+y)
      {{-20, +20, -20, +20}, {0, 0, +1}},  // CW rotors (1, 3) faster: body yaws CCW (+z)
  };
  for (const Case& c : cases) {
    PhysicsWorld w(sc);
    std::array<double, 4> cmd;
    for (int r = 0; r < 4; ++r) cmd[r] = hover + c.delta[r];
    w.setMode(0, VehicleMode::kFlying);
    // Start with the rotors already at their speeds so the torque is constant.
    w.teleport(0, {0, 0, 5}, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), hover);
    w.setRotorCommand(0, cmd);
    for (int i = 0; i < 200; ++i) w.step(kDt);
    const Eigen::Vector3d rate = w.state(0).angular_velocity;
    for (int k = 0; k < 3; ++k) {
      if (c.sign[k] == 0) {
        EXPECT_NEAR(rate[k], 0.0, 1e-6) << k;
      } else {
        EXPECT_GT(rate[k] * c.sign[k], 0.05) << k;
      }
    }
  }
  // And the allocation matrix gives the same torque the body feels, to first order.
  const Eigen::Vector4d w2 = Eigen::Vector4d::Constant(hover * hover);
  EXPECT_NEAR((allocationMatrix(v) * w2)[0], v.mass * v.gravity, 1e-9);
  EXPECT_NEAR((allocationMatrix(v) * w2).tail<3>().norm(), 0.0, 1e-12);
}

TEST(Physics, MotorsFollowWithTheirFirstOrderLag) {
  const Scenario sc = emptyScenario();
  PhysicsWorld w(sc);
  w.teleport(0, {0, 0, 5}, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0);
  w.setMode(0, VehicleMode::kFlying);
  w.setRotorCommand(0, {1000, 1000, 1000, 1000});
  const int steps = static_cast<int>(std::lround(sc.vehicle.motor_time_constant / kDt));
  for (int i = 0; i < steps; ++i) w.step(kDt);
  EXPECT_NEAR(w.state(0).rotor_speed[0], 1000 * (1 - std::exp(-1.0)), 1e-6);
  w.setRotorCommand(0, {5000, 5000, 5000, 5000});  // beyond the maximum: saturates
  for (int i = 0; i < 400; ++i) w.step(kDt);
  EXPECT_NEAR(w.state(0).rotor_speed[0], sc.vehicle.rotor_speed_max, 1e-3);
}

TEST(Collision, DrivingIntoABoxCountsExactlyOneObstacleCollision) {
  Scenario sc = emptyScenario();
  Obstacle box;
  box.center = Eigen::Vector3d(3, 0, 2);
  box.size = Eigen::Vector3d(1, 4, 4);
  sc.obstacles.push_back(box);
  WorldSim world(sc);
  const double hover = sc.vehicle.hoverRotorSpeed();
  world.physics().teleport(0, {0, 0, 2}, Eigen::Quaterniond::Identity(), {2.0, 0, 0}, hover);
  world.physics().setMode(0, VehicleMode::kFlying);
  int obstacle = 0, other = 0;
  for (int tick = 0; tick < 400; ++tick) {  // 4 s: hits, bounces, falls to the ground
    world.command(0, rotors({hover, hover, hover, hover}, true));
    for (const ContactEpisode& e : world.advance()) {
      (e.kind == ContactEpisode::Kind::kObstacle ? obstacle : other)++;
      EXPECT_EQ(e.obstacle_index, 0u);
      EXPECT_NEAR(e.position.x(), 2.5, 0.05);
      EXPECT_GT(e.relative_speed, 1.0);
    }
  }
  EXPECT_EQ(obstacle, 1);
  EXPECT_EQ(other, 0);  // the crashed vehicle's fall to the ground is not another collision
  EXPECT_EQ(world.state(0).mode, VehicleMode::kCrashed);
  EXPECT_FALSE(world.inMission(0));
}

TEST(Collision, TwoVehiclesDrivenTogetherCountOneInterAgentCollision) {
  Scenario sc = emptyScenario(2);
  sc.vehicle.linear_drag = 0.0;  // so that they meet at exactly 3 m/s
  WorldSim world(sc);
  const double hover = sc.vehicle.hoverRotorSpeed();
  world.physics().teleport(0, {0, 0, 3}, Eigen::Quaterniond::Identity(), {0, 1.5, 0}, hover);
  world.physics().teleport(1, {0, 3, 3}, Eigen::Quaterniond::Identity(), {0, -1.5, 0}, hover);
  world.physics().setMode(0, VehicleMode::kFlying);
  world.physics().setMode(1, VehicleMode::kFlying);
  int inter = 0, other = 0;
  for (int tick = 0; tick < 400; ++tick) {
    for (std::size_t i = 0; i < 2; ++i) world.command(i, rotors({hover, hover, hover, hover}, true));
    for (const ContactEpisode& e : world.advance()) {
      if (e.kind == ContactEpisode::Kind::kVehicle) {
        ++inter;
        EXPECT_EQ(e.vehicle, 1u);
        EXPECT_EQ(e.other_vehicle, 2u);
        EXPECT_NEAR(e.relative_speed, 3.0, 0.1);
      } else {
        ++other;
      }
    }
  }
  EXPECT_EQ(inter, 1);
  EXPECT_EQ(other, 0);
  EXPECT_EQ(world.state(0).mode, VehicleMode::kCrashed);
  EXPECT_EQ(world.state(1).mode, VehicleMode::kCrashed);
}

TEST(Collision, GroundCountsOutsideTakeOffZonesOnly) {
  Scenario sc = emptyScenario(2);
  WorldSim world(sc);
  // Vehicle 1 sinks onto the ground far from its start and goal; vehicle 2 lands back on its start.
  world.physics().teleport(0, {5, -5, 1}, Eigen::Quaterniond::Identity(), {0, 0, -1}, 0.0);
  world.physics().teleport(1, {0.3, 4, 1}, Eigen::Quaterniond::Identity(), {0, 0, -1}, 0.0);
  world.physics().setMode(0, VehicleMode::kFlying);
  world.physics().setMode(1, VehicleMode::kFlying);
  int ground_1 = 0, ground_2 = 0;
  for (int tick = 0; tick < 200; ++tick) {
    for (std::size_t i = 0; i < 2; ++i) world.command(i, rotors({0, 0, 0, 0}, true));
    for (const ContactEpisode& e : world.advance()) {
      ASSERT_EQ(e.kind, ContactEpisode::Kind::kGround);
      (e.vehicle == 1 ? ground_1 : ground_2)++;
    }
  }
  EXPECT_EQ(ground_1, 1);
  EXPECT_EQ(ground_2, 0);
}

TEST(Failsafe, SilentVehicleHoversThenLandsWithoutCollision) {
  const Scenario sc = emptyScenario();
  WorldSim world(sc);
  const double hover = sc.vehicle.hoverRotorSpeed();
  world.physics().teleport(0, {2, 2, 3}, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), hover);
  world.command(0, rotors({hover, hover, hover, hover}, true));
  world.physics().setMode(0, VehicleMode::kFlying);
  std::size_t collisions = 0;
  double z_at_1s = 0;
  for (int tick = 0; tick < 1200; ++tick) {  // no command after tick 0
    collisions += world.advance().size();
    if (tick == 100) z_at_1s = world.state(0).position.z();
    if (tick == 49) {
      EXPECT_EQ(world.state(0).mode, VehicleMode::kFlying);
    }
    if (tick == 51) {
      EXPECT_EQ(world.state(0).mode, VehicleMode::kFailsafe);
    }
  }
  EXPECT_EQ(collisions, 0u);
  EXPECT_NEAR(z_at_1s, 3.0, 0.1);  // hovering
  const VehicleState s = world.state(0);
  EXPECT_EQ(s.mode, VehicleMode::kFailsafe);
  EXPECT_NEAR(s.position.z(), sc.vehicle.radius, 0.02);  // down on the ground
  EXPECT_NEAR(s.position.x(), 2.0, 0.1);
  EXPECT_LT(s.rotor_speed[0], 1.0);  // stopped (the motor lag decays towards 0)
  EXPECT_FALSE(world.inMission(0));
}

// A restarted agent gets its vehicle back only once the failsafe has landed it; it then takes off where it
// stands, and touching the ground there again is no collision (that spot is its take-off zone now).
TEST(Failsafe, ALandedFailsafeVehicleIsHandedBackAndTakesOffWhereItStands) {
  const Scenario sc = emptyScenario();
  WorldSim world(sc);
  const double hover = sc.vehicle.hoverRotorSpeed();
  world.physics().teleport(0, {5, -5, 2}, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), hover);
  world.command(0, rotors({hover, hover, hover, hover}, true));
  world.physics().setMode(0, VehicleMode::kFlying);
  for (int tick = 0; tick < 100; ++tick) world.advance();
  ASSERT_EQ(world.state(0).mode, VehicleMode::kFailsafe);
  EXPECT_FALSE(world.handBack(0)) << "still hovering in the failsafe";
  EXPECT_EQ(world.state(0).mode, VehicleMode::kFailsafe);
  for (int tick = 0; tick < 800; ++tick) EXPECT_TRUE(world.advance().empty());
  ASSERT_NEAR(world.state(0).position.z(), sc.vehicle.radius, 0.02);
  EXPECT_TRUE(world.handBack(0));
  EXPECT_EQ(world.state(0).mode, VehicleMode::kLanded);
  EXPECT_TRUE(world.inMission(0));
  for (int i = 0; i < 100; ++i) {  // up, then let it drop back onto the same spot
    world.command(0, rotors({800, 800, 800, 800}, true));
    EXPECT_TRUE(world.advance().empty());
  }
  EXPECT_EQ(world.state(0).mode, VehicleMode::kFlying);
  for (int i = 0; i < 300; ++i) {
    world.command(0, rotors({0, 0, 0, 0}, true));
    EXPECT_TRUE(world.advance().empty()) << "ground contact in its new take-off zone";
  }
  EXPECT_EQ(world.state(0).mode, VehicleMode::kFlying);
}

TEST(Failsafe, ACrashedVehicleIsNeverHandedBack) {
  const Scenario sc = emptyScenario();
  WorldSim world(sc);
  world.physics().setMode(0, VehicleMode::kCrashed);
  EXPECT_FALSE(world.handBack(0));
  EXPECT_EQ(world.state(0).mode, VehicleMode::kCrashed);
}

// swarm-world --resume: the clock, the vehicles and the scan numbering go on from a logged tick.
TEST(Resume, AWorldResumedAtALoggedTickGoesOnFromThere) {
  const Scenario sc = emptyScenario(2);
  WorldSim world(sc);
  VehicleState flying = world.state(0), lost = world.state(1);
  flying.position = {1, 2, 3};
  flying.velocity = {0.5, 0, 0};
  flying.mode = VehicleMode::kFlying;
  lost.mode = VehicleMode::kLost;
  world.resumeAt(250, {flying, lost});
  EXPECT_EQ(world.tick(), 250u);
  EXPECT_EQ(world.state(0).position, flying.position);
  EXPECT_EQ(world.state(0).velocity, flying.velocity);
  EXPECT_EQ(world.state(0).mode, VehicleMode::kFlying);
  EXPECT_EQ(world.state(1).mode, VehicleMode::kLost);
  EXPECT_TRUE(world.inMission(0));
  EXPECT_FALSE(world.inMission(1));
  ASSERT_TRUE(world.scanDue());
  LidarScanData scan;
  world.scan(0, scan);
  EXPECT_EQ(scan.seq, 26u);  // the scans of ticks 0, 10, ..., 250, as the first world numbered them
  EXPECT_DOUBLE_EQ(scan.stamp, 2.5);
  // Hover rotor speeds: a flying vehicle does not drop out of the sky while its agent answers the first tick.
  const double hover = sc.vehicle.hoverRotorSpeed();
  world.command(0, rotors({hover, hover, hover, hover}, true));
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(world.advance().empty());
  EXPECT_NEAR(world.state(0).position.z(), 3.0, 0.02);
  EXPECT_EQ(world.state(0).mode, VehicleMode::kFlying);
}

// COMMAND_SETPOINT: the controller next to the vehicle takes it off and holds it at the setpoint, and a
// setpoint that stops arriving is followed along its derivatives (here: a climb at 0.5 m/s).
TEST(Setpoints, TheOnboardControllerTracksASetpointAndExtrapolatesAStaleOne) {
  const Scenario sc = emptyScenario();
  WorldSim world(sc);
  VehicleCommand c;
  c.armed = true;
  c.setpoint = VehicleCommand::Setpoint{0.0, {}};
  c.setpoint->reference.position = Eigen::Vector3d(0, 0, 1.5);
  for (int i = 0; i < 400; ++i) {  // 4 s, a fresh setpoint every tick
    c.setpoint->time = world.time();
    world.command(0, c);
    EXPECT_TRUE(world.advance().empty());
  }
  EXPECT_EQ(world.state(0).mode, VehicleMode::kFlying);
  EXPECT_NEAR((world.state(0).position - Eigen::Vector3d(0, 0, 1.5)).norm(), 0.0, 0.05);
  // One setpoint at t0: at 1.5 m, climbing at 0.5 m/s; then nothing for 0.4 s (less than the failsafe's 0.5 s).
  c.setpoint->time = world.time();
  c.setpoint->reference.velocity = Eigen::Vector3d(0, 0, 0.5);
  world.command(0, c);
  const double t0 = world.time();
  for (int i = 0; i < 40; ++i) world.advance();
  const double climbed = world.state(0).position.z() - 1.5;
  EXPECT_NEAR(climbed, 0.5 * (world.time() - t0), 0.06) << "the stale setpoint is extrapolated, not held";
  EXPECT_EQ(world.state(0).mode, VehicleMode::kFlying);
}

// A dead agent's last setpoint, accelerating, with a long failsafe timeout: the world bridges it for 0.5 s,
// then holds the vehicle where the bridge ended; extrapolating its acceleration for the whole 3 s would fly
// the vehicle 4 m on at 3 m/s.
TEST(Setpoints, AStaleSetpointIsBridgedForHalfASecondThenHeld) {
  Scenario sc = emptyScenario();
  sc.world.failsafe_timeout_s = 3.0;
  WorldSim world(sc);
  VehicleCommand c;
  c.armed = true;
  c.setpoint = VehicleCommand::Setpoint{0.0, {}};
  c.setpoint->reference.position = Eigen::Vector3d(0, 0, 1.5);
  for (int i = 0; i < 400; ++i) {
    c.setpoint->time = world.time();
    world.command(0, c);
    world.advance();
  }
  c.setpoint->time = world.time();
  c.setpoint->reference.velocity = Eigen::Vector3d(0.5, 0, 0);
  c.setpoint->reference.acceleration = Eigen::Vector3d(1.0, 0, 0);
  world.command(0, c);
  for (int i = 0; i < 250; ++i) world.advance();  // 2.5 s without a command
  ASSERT_EQ(world.state(0).mode, VehicleMode::kFlying);
  const double bridge_end = 0.5 * 0.5 + 1.0 * 0.5 * 0.5 / 2;  // 0.375 m
  EXPECT_NEAR(world.state(0).position.x(), bridge_end, 0.15);
  EXPECT_LT(world.state(0).velocity.norm(), 0.2);
}

TEST(Vehicle, StartsLandedAndArmsIntoFlight) {
  const Scenario sc = emptyScenario();
  WorldSim world(sc);
  EXPECT_EQ(world.state(0).mode, VehicleMode::kLanded);
  EXPECT_NEAR(world.state(0).position.z(), sc.vehicle.radius, 1e-9);
  for (int i = 0; i < 100; ++i) {  // on the ground and resting: no collision
    world.command(0, rotors({0, 0, 0, 0}, false));
    EXPECT_TRUE(world.advance().empty());
  }
  EXPECT_NEAR(world.state(0).position.z(), sc.vehicle.radius, 0.01);
  for (int i = 0; i < 100; ++i) {
    world.command(0, rotors({800, 800, 800, 800}, true));
    EXPECT_TRUE(world.advance().empty());
  }
  EXPECT_EQ(world.state(0).mode, VehicleMode::kFlying);
  EXPECT_GT(world.state(0).position.z(), 1.0);
}

}  // namespace
}  // namespace swarm::sim
