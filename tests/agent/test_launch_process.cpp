// swarm-launch end to end: three swarm-agent processes fly given reference trajectories (a test fixture, not
// a planner) with a swarm-world over DDS, in both clock modes; the report matches the fixture; killing the
// launcher leaves no process and no shared-memory segment behind; bad input exits 2 before anything starts.
#include <gtest/gtest.h>

#include <dirent.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include <octomap/OcTree.h>

#include "common/core/process.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"
#include "common/scenario/reference_file.hpp"
#include "common/scenario/scenario.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

// The occupied leaves of the OctoMap an agent left (a .bt file); 0 when it cannot be read.
std::size_t occupiedLeaves(const std::string& path) {
  octomap::OcTree tree(0.1);
  if (!tree.readBinary(path)) return 0;
  std::size_t n = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) n += tree.isNodeOccupied(*it) ? 1 : 0;
  return n;
}

using namespace std::chrono_literals;

const std::string kScenario = test::dataPath("scenarios/open_3.yaml");

// Straight lines from start to goal as quintic B-splines at rest at both ends.
std::string writeReferences(const Scenario& sc) {
  const std::string dir = test::makeTempDir("skyswarm-refs");
  for (const AgentSpec& a : sc.agents) {
    nlohmann::json cps = nlohmann::json::array();
    auto add = [&](const Eigen::Vector3d& p) { cps.push_back({p.x(), p.y(), p.z()}); };
    for (int i = 0; i < 5; ++i) add(a.start);
    const int n = 20;
    for (int j = 1; j < n; ++j) add(a.start + (a.goal - a.start) * j / n);
    for (int i = 0; i < 5; ++i) add(a.goal);
    std::ofstream(dir + "/agent-" + std::to_string(a.id) + ".json")
        << nlohmann::json({{"order", 6}, {"knot_interval_s", 0.5}, {"control_points", cps}}).dump();
  }
  return dir;
}

using test::Launch;

Launch launch(const std::vector<std::string>& extra, const std::string& scenario = kScenario) {
  return test::runLaunch(scenario, extra);
}

TEST(Launch, ReferenceMissionSucceedsAndTheReportMatchesTheFixture) {
  const Scenario sc = loadScenarioFile(kScenario);
  const std::string refs = writeReferences(sc);
  const Launch l = launch({"--references", refs});
  ASSERT_EQ(l.exit, 0) << l.output;
  const nlohmann::json& r = l.report;
  EXPECT_EQ(r["success"], true);
  EXPECT_EQ(r["collisions"]["obstacle"], 0);
  EXPECT_EQ(r["collisions"]["inter_agent"], 0);
  EXPECT_TRUE(std::filesystem::exists(l.out + "/trajectories.png")) << l.output;
  EXPECT_NE(l.output.find("SUCCESS"), std::string::npos);  // the summary
  // Every agent mapped its scans online and left its 3-D map and 2-D grid; agent 3 flew past the wall.
  for (const AgentSpec& spec : sc.agents) {
    const std::string k = std::to_string(spec.id);
    EXPECT_GT(std::filesystem::file_size(l.out + "/map3d-agent-" + k + ".bt"), 100u) << k;
    EXPECT_GT(std::filesystem::file_size(l.out + "/grid2d-agent-" + k + ".png"), 100u) << k;
  }
  for (const nlohmann::json& a : r["agents"]) {
    EXPECT_GT(a["planning"]["mapping_ms"]["count"].get<int>(), 50) << a.dump();  // 10 Hz over > 5 s
  }
  EXPECT_GT(occupiedLeaves(l.out + "/map3d-agent-3.bt"), 100u) << "the wall beside agent 3 is not in its map";
  for (const auto& a : r["agents"]) {
    const AgentSpec& spec = *sc.findAgent(a["id"].get<std::uint32_t>());
    const UniformBSpline ref = loadReferenceFile(refs + "/agent-" + std::to_string(spec.id) + ".json");
    // The fixture's own numbers: where it comes within tolerance of the goal, its length and top speed.
    double reach = -1, length = 0, top = 0;
    Eigen::Vector3d last = ref.evaluate(0);
    for (double t = 0; t <= ref.endTime(); t += 0.001) {
      const Eigen::Vector3d p = ref.evaluate(t);
      top = std::max(top, ref.evaluate(t, 1).norm());
      if (reach < 0) length += (p - last).norm();
      last = p;
      if (reach < 0 && (p - spec.goal).norm() <= sc.mission.goal_tolerance_m) reach = t;
    }
    const double climb = spec.start.z() - sc.vehicle.radius;
    EXPECT_EQ(a["reached_goal"], true);
    EXPECT_NEAR(a["path_length_m"].get<double>(), climb + length, 0.15) << spec.id;
    EXPECT_NEAR(a["max_speed_mps"].get<double>(), top, 0.1) << spec.id;
    // Take-off (a minimum-jerk climb at half v_max, at least 2 s) and then the fixture's time to the goal.
    const double takeoff = std::max(2.0, 1.875 * climb / (0.5 * sc.planner.v_max));
    EXPECT_NEAR(a["time_to_goal_s"].get<double>(), takeoff + reach, 0.5) << spec.id;
  }
}

TEST(Launch, InvalidPeerSamplesAreRejectedCountedAndChangeNothing) {
  const Scenario sc = loadScenarioFile(kScenario);
  const std::string refs = writeReferences(sc);
  const Launch clean = launch({"--references", refs, "--no-plot"});
  ASSERT_EQ(clean.exit, 0) << clean.output;
  // A rogue participant on the mission's domain sends impossible poses and plans for the whole mission.
  std::atomic<bool> done{false};
  std::thread rogue([&] {
    dds::DdsOptions o;
    o.resolve(test::claimDomain(), "localhost", "");
    dds::Participant p(o, "rogue");
    // Each sample in the partition of the agent it claims to be from; the stranger's in agent 2's.
    dds::Writer<Pose> w2(p, 2), w3(p, 3);
    dds::Writer<Path> pw(p, 2);
    dds::Writer<Trajectory> tw(p, 1);
    dds::Writer<Priority> qw(p, 3);
    for (unsigned long long seq = 1u << 20; !done; ++seq) {
      Pose bad;
      bad.agent_id(2);
      bad.header().seq(seq);
      bad.position().x(std::nan(""));
      w2.write(bad);
      Pose stranger;
      stranger.agent_id(77);  // not in the scenario
      stranger.header().seq(seq);
      w2.write(stranger);
      Pose negative;
      negative.agent_id(3);
      negative.header().seq(seq);
      negative.position_sigma(-1.0);
      w3.write(negative);
      // Plans: a waypoint that is no number, a spline of order 0, a request about a stranger, and a valid
      // path from a stranger; with far-off versions that must neither open a barrier nor shadow real samples.
      Path path;
      path.agent_id(2);
      path.version(static_cast<std::uint32_t>(seq));
      path.waypoints({Vec3(), Vec3()});
      path.waypoints()[1].x(std::nan(""));
      pw.write(path);
      path.agent_id(77);
      path.waypoints()[1].x(1.0);
      pw.write(path);
      Trajectory traj;
      traj.agent_id(1);
      traj.version(static_cast<std::uint32_t>(seq));
      traj.order(0);
      traj.knot_interval(0.5);
      tw.write(traj);
      Priority request;
      request.agent_id(3);
      request.version(static_cast<std::uint32_t>(seq));
      request.kind(PRIORITY_REPLAN_REQUEST);
      request.target_agent_id(77);
      qw.write(request);
      std::this_thread::sleep_for(5ms);
    }
  });
  const Launch attacked = launch({"--references", refs, "--no-plot"});
  done = true;
  rogue.join();
  ASSERT_EQ(attacked.exit, 0) << attacked.output;
  for (const auto& a : attacked.report["agents"]) {
    EXPECT_GT(a.value("agent_rejected_samples", 0), 10) << a.dump();
  }
  std::ifstream a(clean.out + "/ground_truth.csv"), b(attacked.out + "/ground_truth.csv");
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  ASSERT_FALSE(sa.str().empty());
  EXPECT_TRUE(sa.str() == sb.str()) << "a rejected sample changed the flight";
}

// Another process that speaks as the world (an end-of-mission clock, the ground truth of agent 2 in agent 2's
// partition) and as agent 1 (well-formed full-throttle commands), once the mission is running, in a planned
// lockstep mission: every such sample is dropped and counted, and the flight is the clean one, bit for bit.
// (Any accepted forgery would show: an ended clock stops the agents, full throttle moves vehicle 1.)
TEST(Launch, ASecondProcessSpeakingForTheWorldOrAnAgentIsIgnored) {
  const Launch clean = launch({"--no-plot"});
  ASSERT_EQ(clean.exit, 0) << clean.output;
  std::atomic<bool> done{false};
  std::atomic<int> forged{0};
  std::thread impostor([&] {
    dds::DdsOptions o;
    o.resolve(test::claimDomain(), "localhost", "");
    dds::Participant p(o, "impostor");
    dds::Reader<Clock> clock(p);
    dds::Writer<Clock> clock_w(p);
    dds::Writer<GroundTruth> truth_w(p, dds::TopicTraits<GroundTruth>::kTopic, dds::agentPartition(2));
    dds::Writer<ControlCommand> command_w(p, 1);
    const Scenario sc = loadScenarioFile(kScenario);
    for (unsigned long long seq = 1u << 30; !done; ++seq) {
      const auto c = clock.latest(0);
      if (!c || c->phase() != PHASE_RUNNING || c->tick() < 50) {
        std::this_thread::sleep_for(5ms);
        continue;
      }
      Clock end = *c;
      end.tick(c->tick() + 1);
      end.header().seq(seq);
      end.phase(PHASE_ENDED);
      clock_w.write(end);
      GroundTruth g;
      g.agent_id(2);
      g.header().stamp(c->header().stamp());
      g.header().seq(seq);
      g.position().z(5.0);
      g.orientation().w(1.0);
      g.state(VEHICLE_FLYING);
      g.command_stamp(-1.0);
      truth_w.write(g);
      ControlCommand cmd;
      cmd.agent_id(1);
      cmd.header().stamp(c->header().stamp());
      cmd.header().seq(seq);
      cmd.tick(c->tick());
      const double w = sc.vehicle.rotor_speed_max;
      cmd.rotor_speed({w, w, w, w});
      cmd.armed(true);
      command_w.write(cmd);
      ++forged;
      std::this_thread::sleep_for(2ms);
    }
  });
  const Launch attacked = launch({"--no-plot"});
  done = true;
  impostor.join();
  ASSERT_EQ(attacked.exit, 0) << attacked.output;
  ASSERT_GT(forged.load(), 100) << "the impostor never saw the mission running";
  EXPECT_GT(attacked.report["rejected_commands"]["by_reason"].value("a second process speaking for the agent id", 0),
            50)
      << attacked.report["rejected_commands"].dump();
  for (const auto& a : attacked.report["agents"]) {
    EXPECT_GT(a.value("agent_rejected_samples", 0), 50) << a.dump();  // the forged clocks, at least
  }
  const std::string a = test::slurp(clean.out + "/ground_truth.csv"),
                    b = test::slurp(attacked.out + "/ground_truth.csv");
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "a forged sample changed the flight";
}

TEST(Launch, RealtimeModeFliesTheReferences) {
  const Scenario sc = loadScenarioFile(kScenario);
  const Launch l = launch({"--references", writeReferences(sc), "--clock", "realtime", "--realtime-factor", "2"});
  ASSERT_EQ(l.exit, 0) << l.output;
  EXPECT_EQ(l.report["clock"], "realtime");
  EXPECT_EQ(l.report["success"], true);
  test::expectRealtimeHeld(l.report);
  // The launcher's summary says how real the time was.
  EXPECT_NE(l.output.find("real time: "), std::string::npos) << l.output;
  EXPECT_NE(l.output.find("sim time slipped "), std::string::npos) << l.output;
}

// The shared-memory files a process has mapped (Fast DDS's segments and port files), from /proc/PID/maps.
std::set<std::string> shmFilesOf(pid_t pid) {
  std::set<std::string> out;
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  std::string line;
  while (std::getline(maps, line)) {
    const auto at = line.find("/dev/shm/");
    if (at != std::string::npos) out.insert(line.substr(at, line.find(' ', at) - at));
  }
  return out;
}

std::vector<pid_t> childrenOf(pid_t parent) {
  std::vector<pid_t> out;
  if (DIR* d = opendir("/proc")) {
    while (dirent* e = readdir(d)) {
      const pid_t pid = static_cast<pid_t>(std::atoi(e->d_name));
      if (pid <= 0) continue;
      std::ifstream stat("/proc/" + std::string(e->d_name) + "/stat");
      std::string line;
      std::getline(stat, line);
      const auto close = line.rfind(')');
      if (close == std::string::npos) continue;
      std::istringstream rest(line.substr(close + 2));
      char state;
      pid_t ppid = 0;
      rest >> state >> ppid;
      if (ppid == parent) out.push_back(pid);
    }
    closedir(d);
  }
  return out;
}

bool alive(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const auto close = line.rfind(')');
  return close != std::string::npos && line[close + 2] != 'Z';
}

class KillLauncher : public ::testing::TestWithParam<int> {};

TEST_P(KillLauncher, LeavesNoProcessAndNoSharedMemoryBehind) {
  const int sig = GetParam();
  const Scenario sc = loadScenarioFile(kScenario);
  const std::string refs = writeReferences(sc);
  const std::string out = test::makeTempDir("skyswarm-kill") + "/out";
  ChildProcess::Options o;
  o.stdout_file = out + ".log";
  // realtime at 1x: the mission is still running when the signal comes.
  ChildProcess launcher({test::binPath("swarm-launch"), kScenario, "--out", out, "--references", refs, "--domain",
                         std::to_string(test::claimDomain()), "--clock", "realtime"},
                        o);
  std::vector<pid_t> children;
  for (int i = 0; i < 100 && children.size() < 4; ++i) {  // the world and three agents
    std::this_thread::sleep_for(50ms);
    children = childrenOf(launcher.pid());
  }
  ASSERT_EQ(children.size(), 4u);
  std::this_thread::sleep_for(3s);  // flying
  std::set<std::string> segments = shmFilesOf(launcher.pid());
  for (pid_t c : children) {
    const auto mine = shmFilesOf(c);
    segments.insert(mine.begin(), mine.end());
  }
  ASSERT_FALSE(segments.empty()) << "the processes use no shared memory: this test would prove nothing";
  launcher.signal(sig);
  const auto status = launcher.wait(30s);
  ASSERT_TRUE(status.has_value());
  for (int i = 0; i < 200; ++i) {  // SIGKILL: the children stop on their own (PR_SET_PDEATHSIG)
    bool any = false;
    for (pid_t c : children) any = any || alive(c);
    if (!any) break;
    std::this_thread::sleep_for(50ms);
  }
  for (pid_t c : children) {
    EXPECT_FALSE(alive(c)) << "child " << c << " survived signal " << sig;
    if (alive(c)) ::kill(c, SIGKILL);  // do not leave it to the next test
  }
  for (const std::string& f : segments) {
    EXPECT_FALSE(std::filesystem::exists(f)) << f << " was left behind after signal " << sig;
  }
  if (sig != SIGKILL) {
    EXPECT_EQ(*status, 1);  // interrupted = the mission did not succeed
  }
}

INSTANTIATE_TEST_SUITE_P(Signals, KillLauncher, ::testing::Values(SIGINT, SIGTERM, SIGKILL),
                         [](const ::testing::TestParamInfo<int>& p) {
                           return p.param == SIGINT ? "SIGINT" : p.param == SIGTERM ? "SIGTERM" : "SIGKILL";
                         });

TEST(Launch, MalformedScenarioExitsTwoBeforeAnyProcessStarts) {
  const std::string dir = test::makeTempDir("skyswarm-bad");
  const std::string bad = dir + "/bad.yaml";
  std::ofstream(bad) << "name: bad\nseed: 1\nworld: {bounds: {min: [0, 0, 0], max: [9, 9, 3]}}\n"
                        "agents:\n  - {id: 1, priority: 1, start: [1, 1, 1], goal: [8, 8, 1]}\n"
                        "  - {id: 1, priority: 2, start: [4, 1, 1], goal: [8, 1, 1]}\n";
  const Launch l = launch({}, bad);
  EXPECT_EQ(l.exit, 2);
  EXPECT_NE(l.output.find("bad.yaml"), std::string::npos) << l.output;
  EXPECT_NE(l.output.find("duplicate agent id"), std::string::npos) << l.output;
  EXPECT_FALSE(std::filesystem::exists(l.out)) << "something was started or written";
}

TEST(Launch, BrokenReferenceFileExitsTwoBeforeAnyProcessStarts) {
  const Scenario sc = loadScenarioFile(kScenario);
  const std::string refs = writeReferences(sc);
  std::ofstream(refs + "/agent-2.json") << R"({"order": 6, "knot_interval_s": -1, "control_points": []})";
  const Launch l = launch({"--references", refs});
  EXPECT_EQ(l.exit, 2);
  EXPECT_NE(l.output.find("agent-2.json: knot_interval_s"), std::string::npos) << l.output;
  EXPECT_FALSE(std::filesystem::exists(l.out));
}

}  // namespace
}  // namespace swarm
