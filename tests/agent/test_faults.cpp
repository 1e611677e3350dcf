// Fault tests: whole missions (swarm-world and one swarm-agent process per vehicle over DDS) in which a part
// fails, and the rest of the swarm must stay safe. Each checks the world's report: no collision, every pair of
// vehicles at least d_uav apart, the other vehicles at their goals; and, from the report's events (the peers'
// swarm/status samples name the peers they count out), that every peer noticed in time.
//   - an agent SIGKILLed, or frozen with SIGSTOP for 2 s, as it reaches the middle of transition-4, where the
//     three others pass after it (realtime): its vehicle fails safe there, on their paths; every peer notices
//     within 1 s of its last command (the world counts it out of the clock once its failsafe starts) and keeps
//     clear of where it hovers and lands. The control: the same mission with planner.peer_down_handling
//     false (the peers ignore the clock's word and trust its last trajectory) must fail those assertions;
//   - that agent, killed at the crossing, restarted with the same id (realtime): the new process takes the id
//     over once the old one's lease has expired, gets the landed vehicle back, and finishes, and every peer
//     takes it back within 1 s (its control: peer_down_handling false); also, killed earlier, when its first
//     tick comes before the old one's failsafe, so that it began to climb before the failsafe took the vehicle;
//   - an agent whose trajectories stop while its poses go on (lockstep, fault injection in swarm-agent):
//     its peers notice that its last trajectory no longer explains it and keep clear of where it is.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <thread>

#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;
using test::MissionSetup;

constexpr double kFailsafeTimeout = 0.5;  // world.failsafe_timeout_s (the default, transition-4 keeps it)

// transition-4; `unhandled`: a test-only planner flag that turns a fault's handling off (the control), e.g.
// "peer_down_handling".
MissionSetup transition(const std::vector<std::string>& world_args, const std::string& unhandled = "") {
  MissionSetup s;
  s.scenario = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/transition-4.yaml";
  if (!unhandled.empty()) {
    const std::string copy = test::makeTempDir("skyswarm-unhandled") + "/transition-4-unhandled.yaml";
    std::ofstream(copy) << test::slurp(s.scenario) << "planner: {" << unhandled << ": false}\n";
    s.scenario = copy;
  }
  s.agent_binary = "swarm-agent";
  s.agents = 4;
  s.world_args = world_args;
  s.wall_timeout_s = 200;
  return s;
}

// The states agent `id`'s statuses gave the world, in order: the report's agent_state events.
struct StateChange {
  double t;
  std::string state, detail;
};
std::vector<StateChange> statesOf(const nlohmann::json& report, unsigned id) {
  std::vector<StateChange> out;
  for (const auto& e : report["events"]) {
    if (e["kind"] == "agent_state" && e["agent"] == id) out.push_back({e["t"], e["state"], e["detail"]});
  }
  return out;
}
std::string describe(const std::vector<StateChange>& changes) {
  std::string out;
  for (const StateChange& c : changes) out += "  t=" + std::to_string(c.t) + " " + c.state + ": " + c.detail + "\n";
  return out;
}
// The index of the first change to `state` at or after `from` (with this detail, when given); -1: none.
int firstChange(const std::vector<StateChange>& changes, const std::string& state, double from = -1.0,
                const std::string& detail = "") {
  for (std::size_t i = 0; i < changes.size(); ++i) {
    if (changes[i].t >= from && changes[i].state == state && (detail.empty() || changes[i].detail == detail)) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

// The first sim time at which vehicle `id` is in `mode` in ground_truth.csv (< 0: never).
double firstInMode(const std::string& csv, unsigned id, const std::string& mode) {
  std::istringstream in(csv);
  std::string line;
  while (std::getline(in, line)) {
    double t = 0;
    unsigned row_id = 0;
    if (std::sscanf(line.c_str(), "%lf,%u", &t, &row_id) == 2 && row_id == id &&
        line.find("," + mode) != std::string::npos) {
      return t;
    }
  }
  return -1.0;
}

// When the world first learnt (at or after `from`), from agent `agent`'s swarm/status, what event `kind` says
// of `peer`, e.g. that it counts `peer` out: "peer_down_seen" (< 0: never).
double eventAt(const nlohmann::json& report, const std::string& kind, unsigned agent, unsigned peer,
               double from = 0.0) {
  for (const auto& e : report["events"]) {
    if (e["kind"] == kind && e["agent"] == agent && e["peer"] == peer && e["t"].get<double>() >= from) {
      return e["t"].get<double>();
    }
  }
  return -1.0;
}

// Every other agent noticed that `down` was counted out within 1 s of its last command (its failsafe starts
// failsafe_timeout after that), as its status samples told the world.
void expectPeersNoticed(const test::MissionRun& run, unsigned down) {
  const double failsafe = firstInMode(run.ground_truth_csv, down, "failsafe");
  ASSERT_GT(failsafe, 0.0) << "vehicle " << down << " never went to failsafe";
  const double last_command = failsafe - kFailsafeTimeout;
  for (unsigned peer = 1; peer <= 4; ++peer) {
    if (peer == down) continue;
    const double noticed = eventAt(run.report, "peer_down_seen", peer, down);
    EXPECT_GT(noticed, last_command) << "agent " << peer << " never noticed agent " << down << "\n"
                                     << run.report["events"].dump(1);
    EXPECT_LE(noticed - last_command, 1.0) << "agent " << peer << " noticed agent " << down << " late";
  }
}

// Vehicle `id` ended on the ground.
void expectLanded(const test::MissionRun& run, unsigned id) {
  const test::GtRow* last = nullptr;
  const auto rows = test::parseGroundTruth(run.ground_truth_csv);
  for (const auto& r : rows) {
    if (r.id == id) last = &r;
  }
  ASSERT_NE(last, nullptr);
  EXPECT_LT(last->z, 0.3) << "vehicle " << id << " did not land";
}

// Agent 1, the highest priority, flies straight through the middle while the others wait for it there (at
// t = 9.2 s it is 0.5 m short of it): killed or frozen then, its vehicle coasts on for the failsafe timeout,
// then hovers 1 s and descends at 0.5 m/s, right where the others cross after it.
enum class Fault { kKill, kFreeze };
struct FaultCase {
  Fault fault;
  bool handling;
};
std::string faultName(const ::testing::TestParamInfo<FaultCase>& info) {
  return info.param.fault == Fault::kKill ? "Killed" : "FrozenForTwoSeconds";
}
constexpr double kAtTheMiddle = 9.2;

class DownAtTheCrossing : public ::testing::TestWithParam<FaultCase> {
 protected:
  test::MissionRun fly() {
    test::RunningMission m =
        test::startMission(transition({"--clock", "realtime"}, GetParam().handling ? "" : "peer_down_handling"));
    EXPECT_TRUE(test::waitForSimTime(m, kAtTheMiddle));
    if (GetParam().fault == Fault::kKill) {
      m.agents[1]->signal(SIGKILL);
    } else {
      m.agents[1]->signal(SIGSTOP);
      std::this_thread::sleep_for(2s);
      m.agents[1]->signal(SIGCONT);
    }
    return test::finishMission(m);
  }
};

TEST_P(DownAtTheCrossing, ItsVehicleFailsSafeOnThePeersPathsAndEveryPeerNoticesAndKeepsClear) {
  const test::MissionRun run = fly();
  EXPECT_EQ(run.report["agents"][0]["final_state"], "failsafe") << run.report.dump(1);
  test::expectRealtimeHeld(run.report);  // the 2 s of a freeze were 2 s of sim time too
  // Where it failed safe is where the others cross: within 1 m of the middle.
  const double failsafe = firstInMode(run.ground_truth_csv, 1, "failsafe");
  for (const test::GtRow& r : test::parseGroundTruth(run.ground_truth_csv)) {
    if (r.id == 1 && r.t >= failsafe) {
      EXPECT_LT(std::hypot(r.x, r.y), 1.0) << "vehicle 1 failed safe at t = " << r.t << " off the crossing";
      break;
    }
  }
  test::expectSafeDespite(run.report, {1});
  expectPeersNoticed(run, 1);
  expectLanded(run, 1);
  if (GetParam().fault == Fault::kKill) {
    // The mission ends when the others are at their goals, and says that one vehicle left it.
    EXPECT_EQ(run.report["end_reason"], "every vehicle still in the mission reached its goal; 1 left it");
    EXPECT_EQ(run.report["success"], false);
  } else {
    EXPECT_EQ(run.agent_exits[0], 0) << "the frozen agent lived on and exited with the mission";
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, DownAtTheCrossing,
                         ::testing::Values(FaultCase{Fault::kKill, true}, FaultCase{Fault::kFreeze, true}), faultName);
// The controls: the same missions with planner.peer_down_handling false must go red. Disabled, as they fail by
// design; run them by hand: test_faults --gtest_also_run_disabled_tests --gtest_filter='*WithoutTheHandling*'.
// (Measured: no peer notices; they still kept 1.16-1.29 m from the failed vehicle, as their lidar maps it once
// it has coasted out of the sphere carved around its last pose.)
INSTANTIATE_TEST_SUITE_P(DISABLED_FaultsWithoutTheHandling, DownAtTheCrossing,
                         ::testing::Values(FaultCase{Fault::kKill, false}, FaultCase{Fault::kFreeze, false}),
                         faultName);

// The killed agent is started again 1 s later, as a supervisor would; killed at the crossing, as in
// DownAtTheCrossing, so that its failsafe lands it where the others cross after it, and it takes off again
// there. Until its old process's lease expires the world refuses the new one as a second process speaking for
// the id; then it takes the id over, the failsafe's landed vehicle is handed back, and the new process takes
// off where it stands and finishes. Every peer counts it out within 1 s of its last command, takes it back
// within 1 s of the hand-back (no longer counts it out), and plans against its trajectories again within 1 s
// of its first one (no longer finds it off its last). The control: planner.peer_down_handling false.
class Restart : public ::testing::TestWithParam<bool> {};

TEST_P(Restart, AKilledAgentRestartedWithTheSameIdRejoinsAndFinishes) {
  test::RunningMission m =
      test::startMission(transition({"--clock", "realtime"}, GetParam() ? "" : "peer_down_handling"));
  ASSERT_TRUE(test::waitForSimTime(m, kAtTheMiddle));
  const double before_kill = test::simTimeOf(m);
  m.agents[1]->signal(SIGKILL);
  const double after_kill = test::simTimeOf(m);
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(test::restartAgent(m, 1), 128 + SIGKILL);
  const test::MissionRun run = test::finishMission(m);
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  test::expectSafeSuccess(run.report);
  test::expectRealtimeHeld(run.report);
  EXPECT_EQ(run.report["restarted_agents"], nlohmann::json::array({1})) << run.report.dump(1);
  EXPECT_EQ(run.report["lost_agents"], nlohmann::json::array()) << run.report.dump(1);
  // The vehicle went through the failsafe (the failsafe timeout after its last command, which came at most a
  // tick or two before the kill), landed, and flew again from where it stood.
  const double failsafe = firstInMode(run.ground_truth_csv, 1, "failsafe");
  EXPECT_GE(failsafe, before_kill + kFailsafeTimeout - 0.03);
  EXPECT_LE(failsafe, after_kill + kFailsafeTimeout + 0.03);
  expectPeersNoticed(run, 1);
  double handed_back = -1.0;
  for (const auto& e : run.report["events"]) {
    if (e["kind"] == "handed_back" && e["agent"] == 1) handed_back = e["t"];
  }
  ASSERT_GT(handed_back, failsafe) << run.report.dump(1);
  // Its statuses (which the world applies only from the process that speaks for the id): after the hand-back
  // a climb where the vehicle stood, then flight, and never a failure.
  const std::vector<StateChange> states = statesOf(run.report, 1);
  const int climb =
      firstChange(states, "taking_off", handed_back, "climbing to the start altitude where the vehicle stands");
  EXPECT_GE(climb, 0) << describe(states);
  const int flying = firstChange(states, "flying", handed_back);
  ASSERT_GT(flying, climb) << describe(states);
  const double flying_again = states[static_cast<std::size_t>(flying)].t;
  EXPECT_LT(firstChange(states, "failed"), 0) << describe(states);
  EXPECT_EQ(run.report["agents"][0]["final_state"], "flying") << run.report.dump(1);
  EXPECT_EQ(run.agent_exits[0], 0);
  // Taken back by every peer.
  for (unsigned peer = 2; peer <= 4; ++peer) {
    const double back = eventAt(run.report, "peer_down_cleared", peer, 1, handed_back);
    EXPECT_GE(back, handed_back) << "agent " << peer << " never took agent 1 back\n" << run.report["events"].dump(1);
    EXPECT_LE(back - handed_back, 1.0) << "agent " << peer << " took agent 1 back late";
    const double off = eventAt(run.report, "peer_off_trajectory_seen", peer, 1, handed_back);
    if (off < 0) continue;  // it had a fresh trajectory of agent 1's all along
    const double on = eventAt(run.report, "peer_off_trajectory_cleared", peer, 1, off);
    EXPECT_GE(on, off) << "agent " << peer << " never planned against agent 1's trajectories again";
    EXPECT_LE(on - flying_again, 1.0) << "agent " << peer << " planned against agent 1's trajectories late";
    std::printf("agent %u: took agent 1 back at t = %.2f s, its trajectories at t = %.2f s (it flew at %.2f s)\n", peer,
                back, on, flying_again);
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, Restart, ::testing::Values(true));
// The control, with planner.peer_down_handling false: run by hand, as for DownAtTheCrossing.
INSTANTIATE_TEST_SUITE_P(DISABLED_FaultsWithoutTheHandling, Restart, ::testing::Values(false));

// The largest step of any vehicle between two consecutive rows of ground_truth.csv [m].
double largestStep(const std::string& csv) {
  std::map<unsigned, test::GtRow> last;
  double largest = 0.0;
  for (const test::GtRow& r : test::parseGroundTruth(csv)) {
    if (auto it = last.find(r.id); it != last.end()) {
      largest = std::max(largest, std::hypot(r.x - it->second.x, r.y - it->second.y, r.z - it->second.z));
    }
    last[r.id] = r;
  }
  return largest;
}

// The world SIGKILLed at the crossing (every vehicle in the air, agent 1 in the middle and the others about to
// pass after it) and started again with --resume: the agents send nothing while it is gone (they answer only
// the clock), then the mission goes on from the last tick of the log, and the report covers all of it.
// Lockstep and realtime. The control: the same world started again without --resume.
struct WorldRestartCase {
  const char* clock;
  bool resume;
};
std::string worldRestartName(const ::testing::TestParamInfo<WorldRestartCase>& info) {
  return std::string(info.param.clock) + (info.param.resume ? "" : "WithoutResume");
}
class WorldRestart : public ::testing::TestWithParam<WorldRestartCase> {};

TEST_P(WorldRestart, TheWorldKilledMidMissionResumesAndTheMissionFinishes) {
  test::RunningMission m = test::startMission(transition({"--clock", GetParam().clock}));
  ASSERT_TRUE(test::waitForSimTime(m, kAtTheMiddle));
  m.world->signal(SIGKILL);
  std::this_thread::sleep_for(1s);
  const double killed_at = test::simTimeOf(m);
  EXPECT_EQ(
      test::restartWorld(m, GetParam().resume ? std::vector<std::string>{"--resume"} : std::vector<std::string>{}),
      128 + SIGKILL);
  const test::MissionRun run = test::finishMission(m);
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  test::expectSafeSuccess(run.report);
  if (std::string(GetParam().clock) == "realtime") test::expectRealtimeHeld(run.report);  // the resumed world's run
  EXPECT_EQ(run.report["lost_agents"], nlohmann::json::array()) << run.report.dump(1);
  double resumed = -1.0;
  for (const auto& e : run.report["events"]) {
    if (e["kind"] == "world_resumed") resumed = e["t"];
  }
  EXPECT_NEAR(resumed, killed_at, 0.011) << run.report.dump(1);  // the last tick in the log
  // The report covers the whole mission: the time to the goals counts from the start.
  for (const auto& a : run.report["agents"]) EXPECT_GT(a["time_to_goal_s"].get<double>(), resumed) << a.dump(1);
  EXPECT_LT(largestStep(run.ground_truth_csv), 0.05) << "a vehicle jumped at the resume";
  for (unsigned id = 1; id <= 4; ++id) {
    EXPECT_EQ(run.agent_exits[id - 1], 0) << "agent " << id;
    // The agents waited for the world instead of giving up: none failed. (In realtime some brake to a hover
    // for about a second after the resume, "no safe trajectory": safe, if not smooth.)
    const std::vector<StateChange> states = statesOf(run.report, id);
    EXPECT_LT(firstChange(states, "failed"), 0) << "agent " << id << "\n" << describe(states);
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, WorldRestart,
                         ::testing::Values(WorldRestartCase{"lockstep", true}, WorldRestartCase{"realtime", true}),
                         worldRestartName);
// The controls, the world started again without --resume: run by hand, as for DownAtTheCrossing.
INSTANTIATE_TEST_SUITE_P(DISABLED_FaultsWithoutTheHandling, WorldRestart,
                         ::testing::Values(WorldRestartCase{"lockstep", false}, WorldRestartCase{"realtime", false}),
                         worldRestartName);

TEST(Faults, ResumingWithoutALogIsBadInput) {
  const std::string dir = test::makeTempDir("skyswarm-resume");
  std::string out;
  EXPECT_EQ(test::runCommand({std::string(SKYSWARM_BIN_DIR) + "/swarm-world", "--scenario", "transition-4", "--out",
                              dir, "--resume", "--domain", std::to_string(test::claimDomain())},
                             &out),
            2);
  EXPECT_NE(out.find(dir + "/ground_truth.csv: cannot read it"), std::string::npos) << out;
}

// Agent 1, the highest priority (the others plan around its trajectories), stops sharing them at 4 s and
// flies on. Its last trajectory ends by 4 s + the horizon (7 segments of 0.5 s); past its end the vehicle
// leaves it, and a peer takes it for off its trajectory once that is 1.5 s old and the pose 0.5 m off it.
// Every peer (all are within reach at the crossing) must notice within 1 s of that end, and the mission
// stays safe. Lockstep: the same times on any host.
constexpr double kSilentFrom = 4.0, kHorizon = 7 * 0.5;
class SilentTrajectories : public ::testing::TestWithParam<bool> {};

TEST_P(SilentTrajectories, APeerWhoseTrajectoriesStopWhileItsPosesGoOnIsNoticedByEveryPeerAndKeptClearOf) {
  MissionSetup s = transition({}, GetParam() ? "" : "off_trajectory_handling");
  s.agent_args = {{"--inject-fault", "silent-trajectories@" + std::to_string(kSilentFrom)}};
  const test::MissionRun run = test::runMission(s);
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  test::expectSafeSuccess(run.report);
  std::map<unsigned, double> noticed;  // each peer's first notice
  for (const auto& e : run.report["events"]) {
    if (e["kind"] == "peer_off_trajectory_seen" && e["peer"] == 1 && e["t"].get<double>() > kSilentFrom) {
      noticed.emplace(e["agent"].get<unsigned>(), e["t"].get<double>());
    }
  }
  for (unsigned peer = 2; peer <= 4; ++peer) {
    ASSERT_EQ(noticed.count(peer), 1u) << "agent " << peer << " never found agent 1 off its last trajectory\n"
                                       << run.report["events"].dump(1);
    EXPECT_LE(noticed[peer], kSilentFrom + kHorizon + 1.0) << "agent " << peer;
    std::printf("agent %u noticed at t = %.2f s\n", peer, noticed[peer]);
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, SilentTrajectories, ::testing::Values(true));
// The control, with planner.off_trajectory_handling false: run by hand, as for DownAtTheCrossing.
INSTANTIATE_TEST_SUITE_P(DISABLED_FaultsWithoutTheHandling, SilentTrajectories, ::testing::Values(false));

TEST(Faults, AnUnknownInjectedFaultIsBadInput) {
  std::string out;
  EXPECT_EQ(test::runCommand({std::string(SKYSWARM_BIN_DIR) + "/swarm-agent", "--scenario", "transition-4", "--id", "1",
                              "--inject-fault", "motors-off@3"},
                             &out),
            2);
  EXPECT_NE(out.find("--inject-fault motors-off@3"), std::string::npos) << out;
}

// The same restart, with the new process's first tick before the old one's failsafe: with a failsafe timeout
// of 3 s the world still flies the killed process's last commands when the new one starts, so the new one
// begins to climb where the vehicle stands; then the failsafe takes the vehicle, and the new process waits
// for it to be handed back instead of giving up (on a busy host a stalled world gives the same order). The
// control: planner.late_failsafe_handling false.
class LateFailsafe : public ::testing::TestWithParam<bool> {};

TEST_P(LateFailsafe, ARestartedAgentWhoseFirstTickComesBeforeTheFailsafeWaitsForItsVehicleAndFinishes) {
  const std::string dir = test::makeTempDir("skyswarm-late-failsafe");
  std::string yaml = test::slurp(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/transition-4.yaml");
  const std::string world_key = "\nworld:\n";
  ASSERT_NE(yaml.find(world_key), std::string::npos);
  yaml.replace(yaml.find(world_key), world_key.size(), world_key + "  failsafe_timeout_s: 3\n");
  if (!GetParam()) yaml += "planner: {late_failsafe_handling: false}\n";
  const std::string scenario = dir + "/transition-4-late-failsafe.yaml";
  std::ofstream(scenario) << yaml;
  MissionSetup setup = transition({"--clock", "realtime"});
  setup.scenario = scenario;
  test::RunningMission m = test::startMission(setup);
  ASSERT_TRUE(test::waitForSimTime(m, 5.0));
  m.agents[1]->signal(SIGKILL);
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(test::restartAgent(m, 1), 128 + SIGKILL);
  const test::MissionRun run = test::finishMission(m);
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  test::expectSafeSuccess(run.report);
  test::expectRealtimeHeld(run.report);
  // The order this test is about, from agent 1's statuses: a climb where the vehicle stands, then the wait for
  // the vehicle (back to starting), then flight again; never a failure.
  const std::vector<StateChange> states = statesOf(run.report, 1);
  const int climb = firstChange(states, "taking_off", 0.0, "climbing to the start altitude where the vehicle stands");
  ASSERT_GE(climb, 0) << describe(states);
  const int wait =
      firstChange(states, "starting", states[static_cast<std::size_t>(climb)].t,
                  "waiting for the world to hand the vehicle back (its failsafe holds it until it has landed)");
  EXPECT_GT(wait, climb) << describe(states);
  EXPECT_GT(firstChange(states, "flying", wait >= 0 ? states[static_cast<std::size_t>(wait)].t : 1e9), wait)
      << describe(states);
  EXPECT_LT(firstChange(states, "failed"), 0) << describe(states);
  EXPECT_EQ(run.report["agents"][0]["final_state"], "flying") << run.report.dump(1);
}

INSTANTIATE_TEST_SUITE_P(Faults, LateFailsafe, ::testing::Values(true));
// The control, with planner.late_failsafe_handling false: run by hand, as for DownAtTheCrossing.
INSTANTIATE_TEST_SUITE_P(DISABLED_FaultsWithoutTheHandling, LateFailsafe, ::testing::Values(false));

}  // namespace
}  // namespace swarm
