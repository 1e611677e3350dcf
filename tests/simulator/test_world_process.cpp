// swarm-world as a process over DDS with scripted agent processes (tests/simulator/scripted_agent.cpp):
// missions in both clock modes, the report against ground truth, lockstep determinism, rejection of bad
// commands, lost agents and failsafe, and refusal of a malformed scenario.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <thread>

#include "common/scenario/scenario.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using test::MissionRun;
using test::MissionSetup;

const std::string kScenario = test::dataPath("scenarios/scripted_3.yaml");

MissionSetup threeAgents(std::vector<std::string> world_args = {}) {
  MissionSetup s;
  s.scenario = kScenario;
  s.agents = 3;
  s.world_args = std::move(world_args);
  return s;
}

// kScenario with extra `world:` keys.
std::string scenarioWithWorldKeys(const std::string& keys) {
  std::ifstream in(kScenario);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  s.replace(s.find("world:\n"), 7, "world:\n" + keys);
  const std::string path = test::makeTempDir("skyswarm-scenario") + "/scenario.yaml";
  std::ofstream(path) << s;
  return path;
}

TEST(WorldProcess, ScriptedMissionSucceedsAndTheReportMatchesGroundTruth) {
  const MissionRun run = test::runMission(threeAgents());
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  for (int e : run.agent_exits) EXPECT_EQ(e, 0);
  const nlohmann::json& r = run.report;
  EXPECT_EQ(r["scenario"], "scripted-3");
  EXPECT_EQ(r["success"], true);
  EXPECT_EQ(r["clock"], "lockstep");
  EXPECT_EQ(r["collisions"]["obstacle"], 0);
  EXPECT_EQ(r["collisions"]["inter_agent"], 0);
  EXPECT_EQ(r["rejected_commands"]["total"], 0);

  // Recompute the report's geometry from the ground-truth log and the scenario.
  const Scenario sc = loadScenarioFile(kScenario);
  const auto rows = test::parseGroundTruth(run.ground_truth_csv);
  ASSERT_GT(rows.size(), 1000u);
  double min_sep = std::numeric_limits<double>::infinity();
  std::map<unsigned, double> clearance;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Eigen::Vector3d p(rows[i].x, rows[i].y, rows[i].z);
    if (p.z() > sc.vehicle.radius + 0.02) {
      const double c = sc.obstacleDistance(p) - sc.vehicle.radius;
      if (!clearance.count(rows[i].id) || c < clearance[rows[i].id]) clearance[rows[i].id] = c;
    }
    for (std::size_t j = i + 1; j < rows.size() && rows[j].t == rows[i].t; ++j) {
      min_sep = std::min(min_sep, (p - Eigen::Vector3d(rows[j].x, rows[j].y, rows[j].z)).norm());
    }
  }
  EXPECT_NEAR(r["min_separation_m"].get<double>(), min_sep, 1e-9);
  EXPECT_NEAR(min_sep, 2.0, 0.02);  // side by side on the ground at take-off
  ASSERT_EQ(r["agents"].size(), 3u);
  for (const auto& a : r["agents"]) {
    const unsigned id = a["id"];
    const AgentSpec* spec = sc.findAgent(id);
    EXPECT_EQ(a["reached_goal"], true);
    EXPECT_NEAR(a["min_obstacle_clearance_m"].get<double>(), clearance[id], 1e-9);
    // Climb from the ground to the start altitude, then the straight line, stopping at the tolerance.
    const double nominal =
        (spec->start.z() - sc.vehicle.radius) + (spec->goal - spec->start).norm() - sc.mission.goal_tolerance_m;
    EXPECT_NEAR(a["path_length_m"].get<double>(), nominal, 0.1) << id;
    EXPECT_GT(a["time_to_goal_s"].get<double>(), 10.0);
    EXPECT_LT(a["max_speed_mps"].get<double>(), 1.1);
  }
  // The box is 1.0 m from vehicle 3's line (its face at y = 3, the line at y = 2): 0.75 m past the radius.
  EXPECT_NEAR(clearance[3], 0.75, 0.05);
  EXPECT_NEAR(clearance[2], 2.75, 0.05);
}

TEST(WorldProcess, LockstepRunsAreIdenticalBitForBit) {
  const MissionRun a = test::runMission(threeAgents());
  const MissionRun b = test::runMission(threeAgents());
  ASSERT_EQ(a.world_exit, 0) << a.world_log;
  ASSERT_EQ(b.world_exit, 0) << b.world_log;
  ASSERT_FALSE(a.ground_truth_csv.empty());
  EXPECT_TRUE(a.ground_truth_csv == b.ground_truth_csv) << "ground truth differs between two lockstep runs";
  EXPECT_EQ(a.report["agents"], b.report["agents"]);
  // Where the wall time went (not compared: it is wall time): one entry per running tick, scan ticks apart,
  // adding up to the running part of the mission.
  const nlohmann::json& t = a.report["lockstep_tick_wall_ms"];
  const double ticks = std::round(a.report["sim_time_s"].get<double>() / 0.01);
  EXPECT_NEAR(t["world"]["count"].get<double>(), ticks, 1.0) << t.dump();
  EXPECT_NEAR(t["answers_scan_ticks"]["count"].get<double>() + t["answers_other_ticks"]["count"].get<double>(), ticks,
              1.0);
  EXPECT_GT(t["answers_scan_ticks"]["count"].get<double>(), ticks / 20) << "scans at 10 Hz";
  const double total = t["world"]["total"].get<double>() + t["answers_scan_ticks"]["total"].get<double>() +
                       t["answers_other_ticks"]["total"].get<double>();
  EXPECT_LE(total, 1e3 * a.report["run_wall_time_s"].get<double>());
  EXPECT_GT(total, 0.8e3 * a.report["run_wall_time_s"].get<double>());
}

TEST(WorldProcess, BadCommandsAreRejectedCountedAndNeverApplied) {
  const MissionRun clean = test::runMission(threeAgents());
  MissionSetup setup = threeAgents();
  setup.agent_args = {{"--bad-commands", "--impostor"}, {"--bad-commands", "--impostor"}, {"--bad-commands"}};
  const MissionRun bad = test::runMission(setup);
  ASSERT_EQ(clean.world_exit, 0) << clean.world_log;
  ASSERT_EQ(bad.world_exit, 0) << bad.world_log;
  const nlohmann::json& rej = bad.report["rejected_commands"];
  EXPECT_GT(rej["total"].get<int>(), 3 * 5 * 1000);
  for (const char* reason : {"negative rotor speed", "rotor speed above the maximum", "unknown agent id",
                             "answers a tick that has not happened", "a second process speaking for the agent id"}) {
    EXPECT_GT(rej["by_reason"].value(reason, 0), 1000) << reason;
  }
  EXPECT_GT(rej["unknown_agent"].get<int>(), 1000);
  for (const auto& a : bad.report["agents"]) EXPECT_GT(a["rejected_commands"].get<int>(), 1000);
  // Never applied: the flight is the clean one, bit for bit.
  EXPECT_TRUE(clean.ground_truth_csv == bad.ground_truth_csv) << "a rejected command changed the flight";
}

TEST(WorldProcess, RealtimeModeFliesTheMission) {
  const MissionRun run = test::runMission(threeAgents({"--clock", "realtime", "--realtime-factor", "2"}));
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  EXPECT_EQ(run.report["clock"], "realtime");
  EXPECT_EQ(run.report["success"], true);
  const double sim = run.report["sim_time_s"], wall = run.report["run_wall_time_s"];
  EXPECT_LE(wall, run.report["wall_time_s"].get<double>()) << "the running part of the world's wall time";
  EXPECT_LT(sim / wall, 2.3);
  test::expectRealtimeHeld(run.report);  // and paced at 2x: at most 2 % of the sim time slipped
  EXPECT_NEAR(run.report["realtime_factor"].get<double>(), 2.0, 2.0 * 0.03) << run.report.dump(1);
}

TEST(WorldProcess, SilentAgentIsDeclaredLostAndTheMissionGoesOn) {
  MissionSetup setup = threeAgents();
  setup.scenario = scenarioWithWorldKeys("  lost_agent_timeout_s: 1.0\n");
  setup.agent_args = {{}, {"--silent-after", "3"}, {}};
  const MissionRun run = test::runMission(setup);
  EXPECT_EQ(run.world_exit, 1) << run.world_log;
  const nlohmann::json& r = run.report;
  EXPECT_EQ(r["success"], false);
  EXPECT_EQ(r["lost_agents"], nlohmann::json::array({2}));
  EXPECT_EQ(r["end_reason"], "every vehicle still in the mission reached its goal; 1 left it");
  EXPECT_EQ(r["collisions"]["obstacle"], 0);  // the failsafe landing is no collision
  EXPECT_EQ(r["agents"][0]["reached_goal"], true);
  EXPECT_EQ(r["agents"][1]["reached_goal"], false);
  EXPECT_EQ(r["agents"][1]["final_state"], "lost");
  EXPECT_EQ(r["agents"][2]["reached_goal"], true);
  // Vehicle 2 came down near where it was when its agent fell silent.
  const auto rows = test::parseGroundTruth(run.ground_truth_csv);
  const test::GtRow* last2 = nullptr;
  for (const auto& row : rows) {
    if (row.id == 2) last2 = &row;
  }
  ASSERT_NE(last2, nullptr);
  EXPECT_LT(last2->z, 0.3);
}

// A non-finite rotor speed from the agent itself is its fault: the world flies that vehicle's failsafe at once
// (it never turns the motors off), and the others finish.
TEST(WorldProcess, NonFiniteCommandIsAFaultAndTheVehicleFailsSafe) {
  MissionSetup setup = threeAgents();
  setup.agent_args = {{}, {"--nan-after", "3"}, {}};
  const MissionRun run = test::runMission(setup);
  EXPECT_EQ(run.world_exit, 1) << run.world_log;
  const nlohmann::json& r = run.report;
  EXPECT_EQ(r["lost_agents"], nlohmann::json::array({2}));
  EXPECT_EQ(r["collisions"]["obstacle"], 0);
  EXPECT_EQ(r["collisions"]["inter_agent"], 0);
  EXPECT_EQ(r["agents"][0]["reached_goal"], true);
  EXPECT_EQ(r["agents"][1]["final_state"], "lost");
  EXPECT_EQ(r["agents"][2]["reached_goal"], true);
  EXPECT_EQ(
      r["rejected_commands"]["by_reason"].value("non-finite rotor speed (a fault: the vehicle went to failsafe)", 0),
      1);
  // It hovered where it was at 3 s, then came down there under the world's autopilot.
  const auto rows = test::parseGroundTruth(run.ground_truth_csv);
  const test::GtRow* at_fault = nullptr;
  const test::GtRow* last2 = nullptr;
  for (const auto& row : rows) {
    if (row.id != 2) continue;
    if (at_fault == nullptr && row.t >= 3.0) at_fault = &row;
    last2 = &row;
  }
  ASSERT_NE(at_fault, nullptr);
  EXPECT_GT(at_fault->z, 0.5);
  EXPECT_LT(last2->z, 0.3);
  EXPECT_LT(std::hypot(last2->x - at_fault->x, last2->y - at_fault->y), 1.0);
}

TEST(WorldProcess, RealtimeSilentVehicleGoesToFailsafeAfterHalfASecond) {
  MissionSetup setup = threeAgents({"--clock", "realtime", "--realtime-factor", "2"});
  setup.agent_args = {{}, {"--silent-after", "3"}, {}};
  const MissionRun run = test::runMission(setup);
  EXPECT_EQ(run.world_exit, 1) << run.world_log;
  EXPECT_EQ(run.report["agents"][1]["final_state"], "failsafe");
  // In the log: flying until just after 3 s, failsafe from 3.5 s of silence at the latest.
  std::istringstream in(run.ground_truth_csv);
  std::string line;
  double first_failsafe = -1;
  while (std::getline(in, line)) {
    double t = 0;
    unsigned id = 0;
    if (std::sscanf(line.c_str(), "%lf,%u", &t, &id) == 2 && id == 2 && line.find(",failsafe") != std::string::npos) {
      first_failsafe = t;
      break;
    }
  }
  EXPECT_GT(first_failsafe, 3.0);
  EXPECT_LT(first_failsafe, 3.0 + 0.5 + 0.3);  // 0.5 s of sim time, plus the agent's lag in realtime
  test::expectRealtimeHeld(run.report);         // those 0.5 s were 0.25 s of wall time at 2x, not less
}

// A world the host did not run for a while (here: stopped for 1.5 s of wall time, 3 s of sim time at 2x) does
// not race through the ticks it missed, which no agent could answer in time: it lets sim time slip, says so,
// and no vehicle fails safe.
TEST(WorldProcess, ARealtimeWorldThatFellBehindSlipsInsteadOfRacing) {
  test::RunningMission mission = test::startMission(threeAgents({"--clock", "realtime", "--realtime-factor", "2"}));
  ASSERT_TRUE(test::waitForSimTime(mission, 2.0));
  mission.world->signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  mission.world->signal(SIGCONT);
  const MissionRun run = test::finishMission(mission);
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  EXPECT_EQ(run.report["success"], true);
  for (const auto& a : run.report["agents"]) EXPECT_EQ(a["final_state"], "flying") << a["id"];
  // The report says so: at factor 2, the 1.5 s stop (less the 50 ms the world may catch up) is about 2.9 s of
  // sim time that slipped, and a tick was 1.5 s late.
  EXPECT_GT(run.report["sim_time_slipped_s"].get<double>(), 2.0 * 1.2) << run.report.dump(1);
  EXPECT_GT(run.report["max_tick_lateness_ms"].get<double>(), 1200.0) << run.report.dump(1);
  const double sim = run.report["sim_time_s"], wall = run.report["wall_time_s"];
  EXPECT_LT(sim / wall, 2.0 * (wall - 1.0) / wall) << "the 1.5 s stop is not made up";
  EXPECT_LT(run.report["realtime_factor"].get<double>(), 2.0 * 0.97) << run.report.dump(1);
}

// An agent that never comes: the world gives up after start_timeout_s and says how far discovery got (its log,
// and start_failure.json instead of a report). The agents that are there do not answer either: each joins only
// once it hears every peer.
TEST(WorldProcess, AnAgentThatNeverJoinsIsNamedWithWhatDiscoveryMatched) {
  MissionSetup setup = threeAgents();
  setup.scenario = scenarioWithWorldKeys("  start_timeout_s: 3.0\n");
  setup.agents = 2;  // agent 3 never starts; 1 and 2 wait to hear it
  setup.wall_timeout_s = 90;
  const MissionRun run = test::runMission(setup);
  EXPECT_NE(run.world_exit, 0) << run.world_log;
  EXPECT_TRUE(run.report.is_null());
  // The start-failure record: agents 1 and 2 are there (their readers matched) but sent nothing, agent 3
  // never came; two command writers matched.
  const nlohmann::json failure = nlohmann::json::parse(test::slurp(run.out_dir + "/start_failure.json"));
  EXPECT_EQ(failure["reason"], "agents 1, 2, 3 did not join within 3 s (world.start_timeout_s)") << failure.dump(1);
  ASSERT_EQ(failure["not_joined"].size(), 3u) << failure.dump(1);
  for (const nlohmann::json& a : failure["not_joined"]) {
    const int there = a["agent"] == 3 ? 0 : 1;
    EXPECT_EQ(a["ground_truth_readers"], there) << a.dump();
    EXPECT_EQ(a["scan_readers"], there) << a.dump();
    EXPECT_EQ(a["last_command_seq"], 0) << a.dump();
  }
  EXPECT_EQ(failure["command_writers"], 2) << failure.dump(1);
}

TEST(WorldProcess, MalformedScenarioExitsTwoBeforeAnythingStarts) {
  const std::string dir = test::makeTempDir("skyswarm-bad");
  const std::string path = dir + "/bad.yaml";
  std::ofstream(path) << "name: bad\nseed: 1\nworld: {bounds: {min: [0, 0, 0], max: [1, 1, 1]}}\nagents: []\n";
  MissionSetup setup;
  setup.scenario = path;
  setup.agents = 0;
  setup.wall_timeout_s = 20;
  const MissionRun run = test::runMission(setup);
  EXPECT_EQ(run.world_exit, 2);
  EXPECT_NE(run.world_log.find("bad.yaml"), std::string::npos) << run.world_log;
  EXPECT_NE(run.world_log.find("agents"), std::string::npos) << run.world_log;
  EXPECT_TRUE(run.report.is_null());  // nothing was written
}

}  // namespace
}  // namespace swarm
