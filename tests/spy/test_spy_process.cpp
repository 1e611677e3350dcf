// swarm-spy against live missions (world and agent processes over DDS): participants names every process
// with its pid and shows a SIGKILLed agent as lost once its lease expires; topics, info, hz and bw see every
// writer; echo's values match the world's ground_truth.csv; and a spy attached to a lockstep mission changes
// nothing in its ground truth.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <atomic>
#include <cmath>
#include <csignal>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/core/process.hpp"
#include "common/dds/participant.hpp"
#include "common/dds/writer.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;

struct SpyRun {
  int exit = -1;
  std::vector<std::string> lines;
  std::string text() const {
    std::string t;
    for (const std::string& l : lines) t += l + "\n";
    return t;
  }
};

std::unique_ptr<ChildProcess> startSpy(int domain, const std::vector<std::string>& args) {
  std::vector<std::string> cmd = {test::binPath("swarm-spy"), "--domain", std::to_string(domain)};
  cmd.insert(cmd.end(), args.begin(), args.end());
  ChildProcess::Options o;
  o.capture_stdout = true;
  return std::make_unique<ChildProcess>(cmd, o);
}

SpyRun finish(ChildProcess& spy, std::chrono::seconds timeout = 60s) {
  SpyRun r;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto line = spy.readLine(
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
    if (!line) break;
    r.lines.push_back(*line);
  }
  const auto status = spy.wait(5s);
  r.exit = status ? *status : spy.stop();
  return r;
}

SpyRun spy(int domain, const std::vector<std::string>& args) { return finish(*startSpy(domain, args)); }

// The table row that names `name` (as a column, not as a prefix of another name).
std::string lineOf(const SpyRun& r, const std::string& name) {
  for (const std::string& l : r.lines) {
    if ((" " + l + " ").find(" " + name + " ") != std::string::npos) return l;
  }
  return "";
}

test::MissionSetup longThree(const std::vector<std::string>& world_args) {
  test::MissionSetup s;
  s.scenario = std::string(SKYSWARM_TEST_DATA_DIR) + "/scenarios/long_3.yaml";
  s.agent_binary = "swarm-agent";
  s.agents = 3;
  s.world_args = world_args;
  s.wall_timeout_s = 200;
  return s;
}

TEST(Spy, InspectsALiveMissionAndSeesAKilledAgentAsLost) {
  test::RunningMission m = startMission(longThree({"--clock", "realtime"}));
  std::this_thread::sleep_for(3s);

  // Every process, with its role and pid, alive.
  const SpyRun ps = spy(m.domain, {"participants", "--duration", "2"});
  ASSERT_EQ(ps.exit, 0) << ps.text();
  EXPECT_NE(lineOf(ps, "swarm-world").find(std::to_string(m.world->pid())), std::string::npos) << ps.text();
  for (const auto& [id, agent] : m.agents) {
    const std::string line = lineOf(ps, "swarm-agent-" + std::to_string(id));
    EXPECT_EQ(line.rfind("agent " + std::to_string(id), 0), 0u) << ps.text();
    EXPECT_NE(line.find(" " + std::to_string(agent->pid()) + " "), std::string::npos) << ps.text();
    EXPECT_NE(line.find("alive"), std::string::npos) << ps.text();
    std::istringstream columns(line);
    std::vector<std::string> c{std::istream_iterator<std::string>(columns), {}};
    ASSERT_GE(c.size(), 10u) << line;
    EXPECT_EQ(c[8], std::to_string(id)) << "speaks for its own id only\n" << ps.text();
  }
  EXPECT_EQ(ps.text().find("warning"), std::string::npos) << ps.text();

  // A second process speaking for agent 2 (well-formed poses, numbered below the real ones, so that nothing
  // would take them even unpinned) is shown, with a warning naming both processes.
  {
    std::atomic<bool> done{false};
    std::thread impostor([&] {
      dds::DdsOptions o;
      o.resolve(m.domain, "localhost", "");
      dds::Participant p(o, "impostor");
      dds::Writer<Pose> w(p, 2);
      Pose pose;
      pose.agent_id(2);
      pose.header().seq(1);
      pose.orientation().w(1.0);
      while (!done) {
        w.write(pose);
        std::this_thread::sleep_for(10ms);
      }
    });
    const SpyRun claims = spy(m.domain, {"participants", "--duration", "2"});
    done = true;
    impostor.join();
    EXPECT_NE(lineOf(claims, "impostor").find(" 2 "), std::string::npos) << claims.text();
    EXPECT_NE(claims.text().find("agent 2 is spoken for by 2 live participants"), std::string::npos) << claims.text();
    EXPECT_NE(claims.text().find("('impostor') speaks for agent 2, which its name does not claim"), std::string::npos)
        << claims.text();
  }

  // Topics with their writers, one endpoint's QoS, rates and bandwidth per agent.
  const SpyRun topics = spy(m.domain, {"topics", "--duration", "2"});
  ASSERT_EQ(topics.exit, 0);
  for (const char* t : {"swarm/clock", "swarm/ground_truth", "swarm/lidar", "swarm/control", "swarm/pose", "swarm/path",
                        "swarm/priority", "swarm/trajectory", "swarm/status", "swarm/collision"}) {
    EXPECT_NE(topics.text().find(t), std::string::npos) << t << "\n" << topics.text();
  }
  // The common options also work after the verb (as in ros2 topic list --...), here --domain; and the world's
  // description is there for watchers.
  {
    ChildProcess::Options o;
    o.capture_stdout = true;
    ChildProcess after({test::binPath("swarm-spy"), "topics", "--duration", "2", "--domain", std::to_string(m.domain)},
                       o);
    const SpyRun r = finish(after);
    EXPECT_EQ(r.exit, 0) << r.text();
    EXPECT_NE(lineOf(r, "swarm/world").find("swarm::WorldDescription"), std::string::npos) << r.text();
    EXPECT_NE(lineOf(r, "swarm/fleet").find("swarm::FleetTruth"), std::string::npos) << r.text();
    EXPECT_NE(r.text().find("swarm/clock"), std::string::npos) << r.text();
  }
  std::istringstream pose_row(lineOf(topics, "swarm/pose"));
  std::string name, type;
  int writers = 0;
  pose_row >> name >> type >> writers;
  EXPECT_EQ(writers, 3) << topics.text();
  // Discovery of every endpoint can take more than a second on a loaded host (CI saw the writers missing).
  const SpyRun info = spy(m.domain, {"info", "swarm/pose", "--duration", "3"});
  EXPECT_NE(info.text().find("writer of swarm-agent-2"), std::string::npos) << info.text();
  EXPECT_NE(info.text().find("reliability: reliable"), std::string::npos) << info.text();
  EXPECT_NE(info.text().find("lease 2 s"), std::string::npos) << info.text();
  for (const char* verb : {"hz", "bw"}) {
    const SpyRun r = spy(m.domain, {verb, "swarm/pose", "--duration", "2"});
    EXPECT_EQ(r.exit, 0) << r.text();
    for (const char* row : {"1 ", "2 ", "3 ", "total "}) {
      bool found = false;
      for (const std::string& l : r.lines) found = found || l.rfind(row, 0) == 0;
      EXPECT_TRUE(found) << verb << " has no row '" << row << "'\n" << r.text();
    }
  }

  // echo: poses of agent 2 as JSON lines, compared with the world's ground truth below.
  const SpyRun echo = spy(m.domain, {"echo", "swarm/pose", "--agent", "2", "--count", "50", "--json"});
  ASSERT_EQ(echo.exit, 0) << echo.text();
  ASSERT_EQ(echo.lines.size(), 50u);
  const SpyRun none = spy(m.domain, {"echo", "swarm/pose", "--agent", "77", "--timeout", "1"});
  EXPECT_EQ(none.exit, 1) << "nothing arrives for agent 77 within the timeout";
  const SpyRun x = spy(m.domain, {"echo", "swarm/pose", "--field", "position.w", "--count", "1"});
  EXPECT_EQ(x.exit, 2) << "a pose has no position.w";
  const SpyRun x_field = spy(m.domain, {"echo", "swarm/pose", "--field", "position.x", "--count", "1"});
  ASSERT_EQ(x_field.exit, 0) << x_field.text();
  ASSERT_EQ(x_field.lines.size(), 2u) << x_field.text();  // the value and the separator
  EXPECT_GT(std::stod(x_field.lines[0]), -1.0) << x_field.text();

  // SIGKILL agent 3 while a spy watches: it shows as lost once its participant lease (5 s) has expired.
  auto watcher = startSpy(m.domain, {"participants", "--duration", "10"});
  std::this_thread::sleep_for(2s);
  m.agents[3]->signal(SIGKILL);
  const SpyRun after = finish(*watcher);
  EXPECT_NE(lineOf(after, "swarm-agent-3").find("lost"), std::string::npos) << after.text();
  EXPECT_NE(lineOf(after, "swarm-agent-1").find("alive"), std::string::npos) << after.text();

  // The rest of the mission is not this test's business (a silent peer's growing keep-out is): end it.
  m.world->signal(SIGTERM);
  const test::MissionRun run = finishMission(m);
  test::expectRealtimeHeld(run.report);  // the spies beside it never held the world back
  std::map<long, Eigen::Vector3d> truth;  // agent 2, by centisecond
  for (const test::GtRow& r : test::parseGroundTruth(run.ground_truth_csv)) {
    if (r.id == 2) truth[std::lround(r.t * 100)] = Eigen::Vector3d(r.x, r.y, r.z);
  }
  int matched = 0;
  for (const std::string& l : echo.lines) {
    const nlohmann::json j = nlohmann::json::parse(l);
    ASSERT_EQ(j["agent_id"], 2);
    const auto it = truth.find(std::lround(j["header"]["stamp"].get<double>() * 100));
    if (it == truth.end()) continue;
    const Eigen::Vector3d p(j["position"]["x"], j["position"]["y"], j["position"]["z"]);
    // The agent's estimate is its ground truth plus noise of position_sigma (none in this scenario).
    EXPECT_LE((p - it->second).norm(), 4 * j["position_sigma"].get<double>() + 1e-9) << l;
    ++matched;
  }
  EXPECT_GT(matched, 40);
}

TEST(Spy, AnAttachedSpyChangesNothingInALockstepRun) {
  test::MissionSetup s;
  s.scenario = std::string(SKYSWARM_TEST_DATA_DIR) + "/scenarios/swap_4.yaml";
  s.agent_binary = "swarm-agent";
  s.agents = 4;
  s.wall_timeout_s = 200;
  const test::MissionRun plain = test::runMission(s);
  ASSERT_EQ(plain.world_exit, 0) << plain.world_log;

  test::RunningMission m = startMission(s);
  std::vector<std::unique_ptr<ChildProcess>> spies;
  spies.push_back(startSpy(m.domain, {"echo", "swarm/pose", "--timeout", "100"}));
  spies.push_back(startSpy(m.domain, {"echo", "swarm/trajectory", "--timeout", "100", "--json"}));
  spies.push_back(startSpy(m.domain, {"hz", "swarm/ground_truth", "--duration", "100"}));
  spies.push_back(startSpy(m.domain, {"bw", "swarm/lidar", "--duration", "100"}));
  spies.push_back(startSpy(m.domain, {"topics", "--duration", "5"}));
  const test::MissionRun watched = finishMission(m);
  int heard = 0;
  for (auto& sp : spies) {
    sp->signal(SIGINT);
    heard += finish(*sp, 10s).lines.empty() ? 0 : 1;
  }
  ASSERT_EQ(watched.world_exit, 0) << watched.world_log;
  EXPECT_EQ(heard, 5) << "every spy printed something";
  EXPECT_TRUE(plain.ground_truth_csv == watched.ground_truth_csv) << "the spies changed the lockstep run";
}

}  // namespace
}  // namespace swarm
