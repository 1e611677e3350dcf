// The mission state machine's transitions, driven tick by tick with synthetic inputs.
#include <gtest/gtest.h>

#include "agent/mission/mission_fsm.hpp"

namespace swarm::agent {
namespace {

MissionConfig config() {
  MissionConfig c;
  c.start = Eigen::Vector3d(0, 0, 1);
  c.goal = Eigen::Vector3d(4, 0, 1);
  c.ground_z = 0.25;
  c.goal_tolerance = 0.3;
  return c;
}

UniformBSpline line(double t0) {
  std::vector<Eigen::Vector3d> cps(5, Eigen::Vector3d(0, 0, 1));
  for (int i = 0; i < 5; ++i) cps.emplace_back(4, 0, 1);
  return UniformBSpline(cps, 6, t0, 0.5);
}

// Steps the machine with the vehicle exactly on its reference (a perfect controller).
struct Harness {
  MissionFsm fsm{config()};
  MissionInputs in;
  MissionOutput out;
  std::optional<UniformBSpline> traj;
  Harness() {
    in.position = Eigen::Vector3d(0, 0, 0.25);
    in.on_ground = true;
  }
  void tick(double dt = 0.01) {
    if (fsm.flyingSince() >= 0 && !traj) traj = line(fsm.flyingSince());
    in.trajectory = traj ? &*traj : nullptr;
    out = fsm.step(in);
    if (out.fly) {
      in.position = out.reference.position;
      in.velocity = out.reference.velocity;
      in.on_ground = in.position.z() < 0.3;
    }
    in.time += dt;
  }
  void runUntil(MissionState s, double max_s) {
    const double end = in.time + max_s;
    while (fsm.state() != s && in.time < end) tick();
  }
};

TEST(MissionFsm, WaitsForTheWorldThenTakesOffFliesAndHoldsAtTheGoal) {
  Harness h;
  for (int i = 0; i < 50; ++i) h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kStarting);
  EXPECT_FALSE(h.out.fly);
  h.in.world_running = true;
  h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kTakingOff);
  EXPECT_TRUE(h.out.changed);
  EXPECT_TRUE(h.out.armed);
  h.runUntil(MissionState::kFlying, 20);
  ASSERT_EQ(h.fsm.state(), MissionState::kFlying);
  EXPECT_NEAR(h.in.position.z(), 1.0, 0.15);
  h.runUntil(MissionState::kGoalReached, 20);
  ASSERT_EQ(h.fsm.state(), MissionState::kGoalReached);
  EXPECT_LT((h.in.position - config().goal).norm(), 0.3);
  for (int i = 0; i < 300; ++i) h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kGoalReached);  // holds (land_at_goal is off)
  EXPECT_EQ(h.out.reference.position, config().goal);
}

TEST(MissionFsm, ATooClosePeerBrakesToAHoverUntilItHasBeenClearForASecond) {
  Harness h;
  h.in.world_running = true;
  h.runUntil(MissionState::kFlying, 20);
  for (int i = 0; i < 50; ++i) h.tick();
  h.in.nearest_peer = 0.4;
  const Eigen::Vector3d v = h.in.velocity;
  h.tick();
  ASSERT_EQ(h.fsm.state(), MissionState::kEmergency);
  EXPECT_NE(h.out.detail.find("peer"), std::string::npos);
  EXPECT_EQ(h.out.reference.velocity, Eigen::Vector3d::Zero());
  // The hold point is ahead, where the vehicle can stop.
  EXPECT_GT((h.out.reference.position - h.in.position).dot(v), -1e-9);
  h.in.nearest_peer = 5.0;
  for (int i = 0; i < 90; ++i) h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kEmergency);  // not yet a second
  for (int i = 0; i < 20; ++i) h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kFlying);
}

TEST(MissionFsm, LostLocalisationAndMissingTrajectoryAreEmergencies) {
  Harness h;
  h.in.world_running = true;
  h.runUntil(MissionState::kFlying, 20);
  h.in.state_age = 0.5;
  h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kEmergency);
  EXPECT_NE(h.out.detail.find("localisation"), std::string::npos);
  h.in.state_age = 0.0;
  for (int i = 0; i < 120; ++i) h.tick();
  ASSERT_EQ(h.fsm.state(), MissionState::kFlying);
  MissionInputs unsafe = h.in;
  unsafe.trajectory_safe = false;
  h.out = h.fsm.step(unsafe);
  EXPECT_EQ(h.fsm.state(), MissionState::kEmergency);
  EXPECT_NE(h.out.detail.find("no safe trajectory"), std::string::npos);
}

TEST(MissionFsm, WaitsInAHoverForTheFirstTrajectoryThenGivesUp) {
  MissionFsm fsm(config());
  MissionInputs in;
  in.world_running = true;
  in.position = Eigen::Vector3d(0, 0, 0.25);
  MissionOutput out;
  while (fsm.state() != MissionState::kFlying && in.time < 20) {
    out = fsm.step(in);
    in.position = out.reference.position;
    in.time += 0.01;
  }
  ASSERT_EQ(fsm.state(), MissionState::kFlying);
  for (int i = 0; i < 90; ++i, in.time += 0.01) out = fsm.step(in);  // no trajectory for 0.9 s
  EXPECT_EQ(fsm.state(), MissionState::kFlying);
  EXPECT_EQ(out.reference.position, config().start);
  for (int i = 0; i < 20; ++i, in.time += 0.01) out = fsm.step(in);
  EXPECT_EQ(fsm.state(), MissionState::kEmergency);
}

TEST(MissionFsm, AVehicleTakenOutByTheWorldFails) {
  Harness h;
  h.in.world_running = true;
  h.runUntil(MissionState::kFlying, 20);
  h.in.vehicle_out = true;
  h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kFailed);
  EXPECT_FALSE(h.out.fly);
  h.in.vehicle_out = false;
  h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kFailed);  // terminal
}

// A restarted agent: its vehicle is still in the world's failsafe when the process starts, and stands where
// the failsafe landed it (away from the start) when it is handed back.
TEST(MissionFsm, BeforeTakeOffAVehicleInFailsafeIsWaitedForThenClimbsWhereItStands) {
  Harness h;
  h.in.world_running = true;
  h.in.vehicle_out = true;
  h.in.position = Eigen::Vector3d(2, 1, 0.25);
  for (int i = 0; i < 50; ++i) h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kStarting);
  EXPECT_FALSE(h.out.fly);
  EXPECT_NE(h.out.detail.find("hand the vehicle back"), std::string::npos) << h.out.detail;
  h.in.vehicle_out = false;  // handed back
  h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kTakingOff);
  // Straight up: the take-off never leaves the vertical line above where the vehicle stood.
  while (h.fsm.state() == MissionState::kTakingOff && h.in.time < 20) {
    h.tick();
    EXPECT_NEAR((h.in.position.head<2>() - Eigen::Vector2d(2, 1)).norm(), 0.0, 1e-9);
  }
  EXPECT_EQ(h.fsm.state(), MissionState::kFlying);
  EXPECT_NEAR((h.in.position - Eigen::Vector3d(2, 1, 1)).norm(), 0.0, 0.15);
}

// A restarted agent whose first tick came while the world still flew the previous process's last commands: it
// climbs where the vehicle stands, the previous process's failsafe begins under it, and it waits for the
// vehicle to be handed back instead of giving up.
TEST(MissionFsm, ARestartedProcessWhoseTakeOffTheFailsafeInterruptsWaitsForTheVehicle) {
  Harness h;
  h.in.world_running = true;
  h.in.previous_process = true;
  h.in.position = Eigen::Vector3d(2, 1, 1.1);  // still flying
  h.in.on_ground = false;
  h.tick();
  ASSERT_EQ(h.fsm.state(), MissionState::kTakingOff);
  for (int i = 0; i < 20; ++i) h.tick();
  h.in.vehicle_out = true;  // the previous process's failsafe
  for (int i = 0; i < 50; ++i) h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kStarting);
  EXPECT_FALSE(h.out.fly);
  EXPECT_NE(h.out.detail.find("hand the vehicle back"), std::string::npos) << h.out.detail;
  h.in.position = Eigen::Vector3d(2.2, 1, 0.25);  // where the failsafe landed it
  h.in.on_ground = true;
  h.in.vehicle_out = false;  // handed back
  h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kTakingOff);
  h.runUntil(MissionState::kFlying, 20);
  EXPECT_EQ(h.fsm.state(), MissionState::kFlying);
}

// The same failsafe during a first process's own take-off is that process's failure.
TEST(MissionFsm, AFirstProcessWhoseTakeOffTheFailsafeInterruptsFails) {
  Harness h;
  h.in.world_running = true;
  h.tick();
  ASSERT_EQ(h.fsm.state(), MissionState::kTakingOff);
  h.in.vehicle_out = true;
  h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kFailed);
}

TEST(MissionFsm, BeforeTakeOffACrashedVehicleFails) {
  Harness h;
  h.in.world_running = true;
  h.in.vehicle_out = true;
  h.in.vehicle_crashed = true;
  h.tick();
  EXPECT_EQ(h.fsm.state(), MissionState::kFailed);
}

TEST(MissionFsm, LandsAtTheGoalWhenAsked) {
  MissionConfig c = config();
  c.land_at_goal = true;
  Harness h;
  h.fsm = MissionFsm(c);
  h.in.world_running = true;
  h.runUntil(MissionState::kLanded, 60);
  EXPECT_EQ(h.fsm.state(), MissionState::kLanded);
  EXPECT_FALSE(h.out.armed);
  EXPECT_NEAR(h.in.position.x(), 4.0, 1e-9);
}

}  // namespace
}  // namespace swarm::agent
