// The agent's tick as a library (agent/core): driven in-process, without DDS, by the world's own tick
// (simulator/sim) through tests/support/in_process_mission. Recorded inputs replay to the same outputs,
// however often the waiting tick was answered; whole missions fly.
#include <gtest/gtest.h>

#include <cstring>

#include "agent/core/agent_core.hpp"
#include "agent/mapping/voxel_map.hpp"
#include "tests/support/in_process_mission.hpp"

namespace swarm {
namespace {

Scenario pillar(double noise = 0.0) {
  return parseScenario(R"(
name: core-pillar
seed: 3
world:
  bounds: {min: [-3, -5, 0], max: [15, 5, 4]}
  obstacles:
    - {type: cylinder, center: [6, 0.2, 2], radius: 0.5, height: 4}
agents:
  - {id: 1, priority: 1, start: [0, 0, 1.0], goal: [12, 0, 1.0]}
mission: {timeout_s: 40, goal_tolerance_m: 0.5}
planner: {localization_noise_m: )" +
                           std::to_string(noise) + "}\n",
                       "core-pillar.yaml");
}

bool sameOutput(const agent::TickOutput& a, const agent::TickOutput& b) {
  if (std::memcmp(a.rotor_speed.data(), b.rotor_speed.data(), sizeof a.rotor_speed) != 0) return false;
  if (a.armed != b.armed || a.estimate.position != b.estimate.position || a.share_pose != b.share_pose) return false;
  if (a.path.has_value() != b.path.has_value() || a.trajectory.has_value() != b.trajectory.has_value()) return false;
  if (a.path && a.path->waypoints != b.path->waypoints) return false;
  if (a.trajectory && a.trajectory->spline.controlPoints() != b.trajectory->spline.controlPoints()) return false;
  return a.messages.size() == b.messages.size();
}

TEST(AgentCore, FliesAMissionInProcess) {
  const Scenario sc = pillar();
  const test::InProcessResult r = test::flyInProcess(sc, 40.0);
  EXPECT_TRUE(r.all_reached);
  EXPECT_EQ(r.collisions, 0);
  ASSERT_EQ(r.path_length.size(), 1u);
  EXPECT_LT(r.path_length[0], 1.2 * 12.0 + 1.0);  // the climb, then close to the straight line
}

TEST(AgentCore, RecordedInputsReplayToTheSameOutputsHoweverOftenTheWaitingTickWasAnswered) {
  const Scenario sc = pillar(0.02);  // with localisation noise: drawn per tick, not per call
  std::vector<agent::TickInput> inputs;
  std::vector<agent::TickOutput> outputs;
  test::flyInProcess(sc, 20.0, [&](const agent::AgentCore&, const agent::TickInput& in, const agent::TickOutput& out) {
    inputs.push_back(in);
    outputs.push_back(out);
  });
  ASSERT_GT(inputs.size(), 1000u);
  ASSERT_FALSE(inputs[0].running);
  agent::AgentCore replay(sc, 1);
  for (int i = 0; i < 37; ++i) replay.step(inputs[0]);  // the world waited longer for someone else
  std::size_t trajectories = 0;
  for (std::size_t k = 1; k < inputs.size(); ++k) {
    const agent::TickOutput out = replay.step(inputs[k]);
    ASSERT_TRUE(sameOutput(out, outputs[k])) << "tick " << inputs[k].tick;
    trajectories += out.trajectory ? 1 : 0;
  }
  EXPECT_GT(trajectories, 20u);  // the planner did run
}

TEST(AgentCore, WaitingTicksNeitherFlyNorPlan) {
  const Scenario sc = pillar();
  agent::AgentCore core(sc, 1);
  agent::TickInput in;
  in.running = false;
  in.own.position = Eigen::Vector3d(0, 0, 0.25);
  for (int i = 0; i < 5; ++i) {
    const agent::TickOutput out = core.step(in);
    EXPECT_FALSE(out.armed);
    EXPECT_EQ(out.rotor_speed[0], 0.0);
    EXPECT_FALSE(out.path);
    EXPECT_FALSE(out.trajectory);
    ASSERT_TRUE(out.status);  // the world learns the agent is there
  }
  EXPECT_EQ(core.planner(), nullptr);
  EXPECT_EQ(core.state(), agent::MissionState::kStarting);
}

// What the core commands once it flies: `mode` and the clock's mode decide; auto sends rotor speeds in
// lockstep and setpoints in realtime, and follows the clock when its mode changes.
struct Commanded {
  int setpoints = 0, rotor_speeds = 0;  // ticks with a setpoint, with non-zero rotor speeds
};
Commanded command(agent::AgentCore& core, bool lockstep, std::uint64_t& tick) {
  Commanded c;
  for (int i = 0; i < 300; ++i, ++tick) {  // 3 s on the ground, running: the vehicle arms and takes off
    agent::TickInput in;
    in.tick = tick;
    in.dt = 0.01;
    in.time = 0.01 * static_cast<double>(tick);
    in.lockstep = lockstep;
    in.running = true;
    in.own.stamp = in.time;
    in.own.command_stamp = in.time - in.dt;
    in.own.position = Eigen::Vector3d(0, 0, 0.25);
    const agent::TickOutput out = core.step(in);
    c.setpoints += out.setpoint ? 1 : 0;
    c.rotor_speeds += out.rotor_speed[0] > 0.0 ? 1 : 0;
    if (out.setpoint) {
      EXPECT_EQ(out.rotor_speed[0], 0.0) << "a setpoint goes with zero rotor speeds";
    }
  }
  return c;
}

// The names swarm-agent --command and a recording's metadata use.
TEST(AgentCore, CommandModesByName) {
  using Mode = agent::AgentCore::CommandMode;
  EXPECT_EQ(agent::AgentCore::commandModeNamed(""), Mode::kAuto);
  EXPECT_EQ(agent::AgentCore::commandModeNamed("auto"), Mode::kAuto);
  EXPECT_EQ(agent::AgentCore::commandModeNamed("rotor-speeds"), Mode::kRotorSpeeds);
  EXPECT_EQ(agent::AgentCore::commandModeNamed("setpoints"), Mode::kSetpoints);
  EXPECT_FALSE(agent::AgentCore::commandModeNamed("Setpoints").has_value());
}

TEST(AgentCore, CommandsRotorSpeedsInLockstepAndSetpointsInRealtimeUnlessTold) {
  using Mode = agent::AgentCore::CommandMode;
  struct Case {
    Mode mode;
    bool lockstep, setpoints;
  };
  for (const Case& k : {Case{Mode::kAuto, true, false}, Case{Mode::kAuto, false, true},
                        Case{Mode::kRotorSpeeds, false, false}, Case{Mode::kSetpoints, true, true}}) {
    agent::AgentCore core(pillar(), 1);
    core.commandMode(k.mode);
    std::uint64_t tick = 1;
    const Commanded c = command(core, k.lockstep, tick);
    SCOPED_TRACE(::testing::Message() << "mode " << static_cast<int>(k.mode) << ", lockstep " << k.lockstep);
    EXPECT_EQ(c.setpoints > 0, k.setpoints);
    EXPECT_EQ(c.rotor_speeds > 0, !k.setpoints);
  }
  // Auto follows the clock: a world resumed in realtime after lockstep gets setpoints from then on.
  agent::AgentCore core(pillar(), 1);
  std::uint64_t tick = 1;
  EXPECT_EQ(command(core, true, tick).setpoints, 0);
  const Commanded after = command(core, false, tick);
  EXPECT_EQ(after.setpoints, 300);
  EXPECT_EQ(after.rotor_speeds, 0);
}

// Unknown space is never a hazard: at every tick of a flight at v_max around a corner with a pillar hidden
// behind it, braking at a_max from any state the vehicle is committed to ends in space its lidar has
// observed (every point of the brake has an observed voxel within the vehicle's height). Committed: the
// trajectory until the next replan can take effect (at most 1.5 replan periods, plus the held knot
// interval). The front end plans through unknown space optimistically; the back end never commits into it.
TEST(AgentCore, NeverCommitsToATrajectoryThatCannotStopInObservedSpace) {
  const Scenario sc = loadScenarioFile(std::string(SKYSWARM_TEST_DATA_DIR) + "/scenarios/hidden_corner.yaml");
  int checked = 0, violations = 0;
  double fastest = 0.0;
  std::string first;
  const test::InProcessResult r = test::flyInProcess(
      sc, 60.0, [&](const agent::AgentCore& core, const agent::TickInput& in, const agent::TickOutput&) {
        const planning::AgentPlanner* planner = core.planner();
        if (core.state() != agent::MissionState::kFlying || planner == nullptr || planner->trajectory() == nullptr) {
          return;
        }
        const UniformBSpline& s = *planner->trajectory();
        fastest = std::max(fastest, s.evaluate(in.time, 1).norm());
        const double until =
            std::min(s.endTime(), in.time + 1.5 / sc.planner.replan_rate_hz + sc.planner.knot_interval);
        const mapping::RollingVoxelMap& seen = core.perception().local();
        for (double t = in.time; t <= until; t += 0.1) {
          const Eigen::Vector3d p = s.evaluate(t), v = s.evaluate(t, 1);
          const Eigen::Vector3d stop = p + v * (v.norm() / (2.0 * sc.planner.a_max));
          for (int k = 0; k <= 10; ++k) {
            const Eigen::Vector3d q = p + (stop - p) * (k / 10.0);
            bool observed = false;
            for (double dz = -sc.vehicle.radius; dz <= sc.vehicle.radius + 1e-9; dz += seen.voxel()) {
              observed =
                  observed || seen.state(seen.indexOf(q + Eigen::Vector3d(0, 0, dz))) != mapping::Occupancy::kUnknown;
            }
            if (!observed && violations++ == 0) first = "t=" + std::to_string(in.time) + " for " + std::to_string(t);
          }
        }
        ++checked;
      });
  EXPECT_TRUE(r.all_reached);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GT(checked, 500);
  EXPECT_GT(fastest, 0.9 * sc.planner.v_max);  // it does fly at v_max on the way
  EXPECT_EQ(violations, 0) << "first at " << first;
}

// swarm/pose goes out at planner.pose_rate_hz on the tick count (25 Hz: every 4th 100 Hz tick) while running,
// and at every waiting tick.
TEST(AgentCore, SharesItsPoseAtThePoseRateOnTheTickCount) {
  int waiting = 0, running = 0, shared = 0;
  test::flyInProcess(pillar(), 5.0,
                     [&](const agent::AgentCore&, const agent::TickInput& in, const agent::TickOutput& out) {
                       if (!in.running) {
                         ++waiting;
                         EXPECT_TRUE(out.share_pose) << "waiting tick " << in.tick;
                         return;
                       }
                       ++running;
                       shared += out.share_pose;
                       EXPECT_EQ(out.share_pose, in.tick % 4 == 0) << "tick " << in.tick;
                     });
  EXPECT_GT(waiting, 0);
  EXPECT_GT(running, 400);
  EXPECT_NEAR(shared, running / 4, 1);
}

TEST(AgentCore, RefusesAnUnknownId) { EXPECT_THROW(agent::AgentCore(pillar(), 9), std::invalid_argument); }

}  // namespace
}  // namespace swarm
