// Whole missions with everything on (mapping, priority RRT, min-snap, B-spline optimisation, control) from
// swarm-launch: the shipped scenarios end with success and no collision in lockstep and realtime; in the
// inverse transition the paths agents publish are uncrossed inside r_thr (paper Fig. 3), checked from outside
// by listening to swarm/path and swarm/priority, while the plain-RRT mode's paths cross.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "agent/front_end/path_geometry.hpp"
#include "agent/front_end/priority_planner.hpp"
#include "common/dds/participant.hpp"
#include "common/dds/reader.hpp"
#include "common/scenario/scenario.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

const std::string kForest = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml";
const std::string kTransition = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/transition-4.yaml";

void expectSuccess(const test::Launch& l) {
  ASSERT_EQ(l.exit, 0) << l.output;
  EXPECT_EQ(l.report["success"], true);
  EXPECT_EQ(l.report["collisions"]["obstacle"], 0);
  EXPECT_EQ(l.report["collisions"]["inter_agent"], 0);
  for (const auto& a : l.report["agents"]) {
    EXPECT_EQ(a["reached_goal"], true) << a.dump();
    EXPECT_GT(a["planning"]["backend_ms"]["count"].get<int>(), 10) << a.dump();
    EXPECT_GT(a["planning"]["frontend_ms"]["count"].get<int>(), 0) << a.dump();
  }
}

TEST(Missions, ForestLockstep) { expectSuccess(test::runLaunch(kForest, {"--no-plot"}, 400)); }
TEST(Missions, ForestRealtime) { expectSuccess(test::runLaunch(kForest, {"--no-plot", "--clock", "realtime"}, 400)); }
TEST(Missions, TransitionRealtime) {
  expectSuccess(test::runLaunch(kTransition, {"--no-plot", "--clock", "realtime"}, 400));
}

struct PathSample {
  double stamp;
  front_end::Path2D path;
};
struct Message {
  std::uint32_t from, target;
  PriorityKind kind;
  double stamp;
};

// Flies `scenario` while listening to swarm/path and swarm/priority; counts the moments (every 0.5 s of sim
// time) at which the rest of a vehicle's current path crosses the rest of the current path of a
// higher-priority vehicle closer than d_che inside the circle of radius r_thr around it, and among them the
// unanswered ones: both paths are older than two replan periods (as the vehicle moves, its circle takes in
// new pieces; it checks at 2 Hz) and the vehicle has not told that peer about it (a re-plan request or a
// yield, the priority rules' fallbacks).
struct CrossingCount {
  test::Launch launch;
  int crossings = 0;   // moments with a crossing
  int unanswered = 0;  // ... that neither vehicle has had a cycle to react to, nor was announced
  int checks = 0;
  std::vector<std::string> examples;
  std::size_t paths = 0;
};

CrossingCount flyAndCountCrossings(const std::string& scenario) {
  const Scenario sc = loadScenarioFile(scenario);
  dds::DdsOptions o;
  o.resolve(test::claimDomain(), "localhost", "");
  dds::Participant spy(o, "crossing-spy");
  dds::ReaderOptions queued;
  queued.queue_capacity = 100000;
  dds::Reader<Path> paths(spy, queued);
  dds::Reader<Priority> priorities(spy, queued);
  CrossingCount c;
  c.launch = test::runLaunch(scenario, {"--no-plot"}, 400);
  std::map<std::uint32_t, std::vector<PathSample>> by_agent;
  for (const Path& p : paths.take()) {
    front_end::Path2D path;
    for (const Vec3& w : p.waypoints()) path.emplace_back(w.x(), w.y());
    by_agent[p.agent_id()].push_back({p.header().stamp(), path});
    ++c.paths;
  }
  std::vector<Message> messages;
  for (const Priority& m : priorities.take()) {
    messages.push_back({m.agent_id(), m.target_agent_id(), m.kind(), m.header().stamp()});
  }
  std::ifstream gt_file(c.launch.out + "/ground_truth.csv");
  std::stringstream gt_text;
  gt_text << gt_file.rdbuf();
  std::map<std::uint32_t, std::map<long, Eigen::Vector2d>> where;  // id -> centisecond -> position
  for (const test::GtRow& r : test::parseGroundTruth(gt_text.str())) {
    where[r.id][std::lround(r.t * 100)] = Eigen::Vector2d(r.x, r.y);
  }
  auto current = [&](std::uint32_t id, double t) -> const PathSample* {
    const PathSample* best = nullptr;
    for (const PathSample& s : by_agent[id]) {
      if (s.stamp <= t) best = &s;
    }
    return best;
  };
  const double period = 1.0 / sc.planner.replan_rate_hz;
  const double told_window = (sc.planner.rrt.max_escalations + 1) * sc.planner.rrt.escalation_interval + 1.0;
  const double end = c.launch.report.value("sim_time_s", 0.0);
  for (double t = 0.5; t < end; t += 0.5) {
    for (const AgentSpec& a : sc.agents) {
      for (const AgentSpec& b : sc.agents) {
        if (!front_end::higherPriority(b.priority, b.id, a.priority, a.id)) continue;
        const PathSample* pa = current(a.id, t);
        const PathSample* pb = current(b.id, t);
        const auto wa = where[a.id].find(std::lround(t * 100));
        const auto wb = where[b.id].find(std::lround(t * 100));
        if (pa == nullptr || pb == nullptr || wa == where[a.id].end() || wb == where[b.id].end()) continue;
        if ((wa->second - wb->second).norm() >= sc.planner.d_che) continue;
        ++c.checks;
        const front_end::Path2D ahead_a = front_end::aheadOf(pa->path, wa->second);
        const front_end::Path2D ahead_b = front_end::aheadOf(pb->path, wb->second);
        if (!front_end::crosses(front_end::clipToCircle(ahead_a, wa->second, sc.planner.r_thr),
                                front_end::clipToCircle(ahead_b, wa->second, sc.planner.r_thr),
                                sc.planner.rrt.crossing_clearance)) {
          continue;
        }
        ++c.crossings;
        // A crossing either side has not had a replan cycle to react to, or that has been announced.
        if (t - pb->stamp < 2 * period || t - pa->stamp < 2 * period) continue;
        bool told = false;
        for (const Message& m : messages) {
          told = told || (m.from == a.id && m.target == b.id && m.stamp <= t + period && m.stamp >= t - told_window &&
                          (m.kind == PRIORITY_REPLAN_REQUEST || m.kind == PRIORITY_YIELD));
        }
        if (!told) {
          ++c.unanswered;
          std::ostringstream why;
          why << "t=" << t << " agent " << a.id << " (path of " << pa->stamp << ") crosses agent " << b.id
              << " (path of " << pb->stamp << ")";
          c.examples.push_back(why.str());
        }
      }
    }
  }
  return c;
}

TEST(Missions, TransitionLockstepUncrossesPathsInsideRthrWhilePlainRrtCrosses) {
  const CrossingCount priority = flyAndCountCrossings(kTransition);
  expectSuccess(priority.launch);
  EXPECT_GT(priority.paths, 8u);
  EXPECT_GT(priority.checks, 50);
  std::string examples;
  for (const std::string& e : priority.examples) examples += e + "\n";
  EXPECT_EQ(priority.unanswered, 0) << "moments with an unanswered crossing inside r_thr:\n" << examples
                                   << priority.launch.out;
  // The agents met conflicts and uncrossed them (their logs say so).
  int uncrossed = 0;
  for (int id = 1; id <= 4; ++id) {
    std::ifstream log(priority.launch.out + "/logs/agent-" + std::to_string(id) + ".log");
    std::stringstream text;
    text << log.rdbuf();
    for (std::size_t at = text.str().find("uncrossed the path"); at != std::string::npos;
         at = text.str().find("uncrossed the path", at + 1)) {
      ++uncrossed;
    }
  }
  EXPECT_GT(uncrossed, 0);

  // The same mission with plain RRT (no path checks): the paths do cross inside r_thr.
  std::ifstream in(kTransition);
  std::stringstream yaml;
  yaml << in.rdbuf() << "planner: {front_end: plain}\n";
  const std::string plain_file = test::makeTempDir("skyswarm-plain") + "/transition-plain.yaml";
  std::ofstream(plain_file) << yaml.str();
  const CrossingCount plain = flyAndCountCrossings(plain_file);
  EXPECT_GT(plain.crossings, 0);
  std::printf("crossing moments inside r_thr: priority %d (unanswered %d) of %d checks; plain %d (unanswered %d) of %d\n",
              priority.crossings, priority.unanswered, priority.checks, plain.crossings, plain.unanswered,
              plain.checks);
}

}  // namespace
}  // namespace swarm
