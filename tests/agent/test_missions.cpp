// Whole missions with everything on (mapping, priority RRT, min-snap, B-spline optimisation, control) from
// swarm-launch: the shipped scenarios end with success, no collision and every pair of vehicles at least d_uav
// apart (from the world's ground truth) in lockstep and realtime, without standing still; the exactly
// symmetric head-on at 1.5 m/s and the antipodal swap of eight vehicles; a pillar hidden behind a corner at
// v_max; in the inverse transition the paths agents publish are uncrossed inside r_thr (paper Fig. 3), checked
// from outside with only what travels on DDS (swarm/path, swarm/priority) and the ground truth, while the
// plain-RRT mode's paths cross.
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
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

const std::string kForest = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml";
const std::string kTransition = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/transition-4.yaml";

// The longest time a vehicle stood still (slower than 0.1 m/s) between its take-off and reaching its goal,
// from the world's ground truth [s].
double longestStandstill(const test::Launch& l, unsigned id, double from, double until) {
  std::ifstream in(l.out + "/ground_truth.csv");
  std::stringstream text;
  text << in.rdbuf();
  double longest = 0.0, since = -1.0, last_t = -1.0;
  Eigen::Vector3d last = Eigen::Vector3d::Zero();
  for (const test::GtRow& r : test::parseGroundTruth(text.str())) {
    if (r.id != id) continue;
    const Eigen::Vector3d p(r.x, r.y, r.z);
    if (last_t >= 0 && r.t > from && r.t < until) {
      const bool still = (p - last).norm() / (r.t - last_t) < 0.1;
      if (still && since < 0) since = r.t;
      if (!still) since = -1.0;
      if (since >= 0) longest = std::max(longest, r.t - since);
    }
    last = p;
    last_t = r.t;
  }
  return longest;
}

// Success, no collision, every pair at least d_uav apart at all times, and no vehicle standing still for long
// on its way (`max_standstill_s`).
void expectSuccess(const test::Launch& l, double max_standstill_s = 5.0) {
  ASSERT_EQ(l.exit, 0) << l.output;
  SCOPED_TRACE(l.out);
  test::expectSafeSuccess(l.report);
  for (const auto& a : l.report["agents"]) {
    EXPECT_EQ(a["reached_goal"], true) << a.dump();
    EXPECT_GT(a["planning"]["backend_ms"]["count"].get<int>(), 10) << a.dump();
    EXPECT_GT(a["planning"]["frontend_ms"]["count"].get<int>(), 0) << a.dump();
    if (a["takeoff_time_s"].is_number() && a["time_to_goal_s"].is_number()) {
      EXPECT_LE(longestStandstill(l, a["id"].get<unsigned>(), a["takeoff_time_s"].get<double>() + 2.0,
                                  a["time_to_goal_s"].get<double>()),
                max_standstill_s)
          << "agent " << a["id"] << " stood still in " << l.out;
    }
  }
}

TEST(Missions, ForestLockstep) { expectSuccess(test::runLaunch(kForest, {"--no-plot"}, 400)); }
TEST(Missions, ForestRealtime) {
  const test::Launch l = test::runLaunch(kForest, {"--no-plot", "--clock", "realtime"}, 400);
  expectSuccess(l);
  test::expectRealtimeHeld(l.report);
}
TEST(Missions, TransitionRealtime) {
  const test::Launch l = test::runLaunch(kTransition, {"--no-plot", "--clock", "realtime"}, 400);
  expectSuccess(l);
  test::expectRealtimeHeld(l.report);
}

// The paper's Fig. 8: two vehicles on one line, exactly symmetric, at 1.5 m/s towards each other.
TEST(Missions, HeadOnAtFullSpeedPassesAtLeastDuavApart) {
  const test::Launch l =
      test::runLaunch(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/head-on-2.yaml", {"--no-plot"}, 300);
  expectSuccess(l, 2.0);
  for (const auto& a : l.report["agents"]) EXPECT_GT(a["max_speed_mps"].get<double>(), 1.4) << a.dump();
}

// Eight vehicles on a circle swap antipodally: all lines meet in the centre at once.
TEST(Missions, EightVehiclesSwapAntipodallyOnACircle) {
  expectSuccess(
      test::runLaunch(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/circle-8.yaml", {"--no-plot"}, 400));
}

// A pillar hidden behind a corner appears late while the vehicle flies at v_max (3 m/s in this scenario).
TEST(Missions, APillarHiddenBehindACornerIsPassedSafely) {
  const std::string scenario = std::string(SKYSWARM_TEST_DATA_DIR) + "/scenarios/hidden_corner.yaml";
  const Scenario sc = loadScenarioFile(scenario);
  const test::Launch l = test::runLaunch(scenario, {"--no-plot"}, 300);
  expectSuccess(l);
  const auto& a = l.report["agents"][0];
  EXPECT_GT(a["max_speed_mps"].get<double>(), 0.9 * sc.planner.v_max) << a.dump();
  EXPECT_GT(a["min_obstacle_clearance_m"].get<double>(), 0.1) << a.dump();
}

struct PathSample {
  double stamp;
  std::uint32_t version;
  front_end::Path2D path;
};
struct Message {
  std::uint32_t from, target;
  PriorityKind kind;
  std::uint32_t conflict_path_version;
  double stamp;
};

// Flies `scenario` while listening to swarm/path and swarm/priority; counts the moments (every 0.5 s of sim
// time) at which the rest of a vehicle's current path crosses (comes closer than crossing_clearance to) the
// rest of the current path of a higher-priority vehicle closer than d_che, inside the circle of radius r_thr
// around it (the vehicle's own path from exemptRadius away from it on, as the front end reads it), and among them the
// unanswered ones: both paths are older than two replan periods (as the vehicle moves, its circle takes in new pieces;
// it checks at 2 Hz) and the vehicle has not sent that peer a re-plan request or a yield about exactly that version of
// its path (the priority rules' fallbacks). Also counts the uncrossings: a new path of a vehicle that no longer crosses
// a higher-priority path its previous one crossed. Everything comes from DDS samples and the world's ground truth,
// nothing from logs.
struct CrossingCount {
  test::Launch launch;
  int crossings = 0;   // moments with a crossing
  int unanswered = 0;  // ... that neither vehicle has had a cycle to react to, nor was announced
  int uncrossed = 0;   // new paths that removed a crossing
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
    by_agent[p.agent_id()].push_back({p.header().stamp(), p.version(), path});
    ++c.paths;
  }
  std::vector<Message> messages;
  for (const Priority& m : priorities.take()) {
    messages.push_back({m.agent_id(), m.target_agent_id(), m.kind(), m.conflict_path_version(), m.header().stamp()});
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
        if (!front_end::crosses(
                front_end::clipToAnnulus(ahead_a, wa->second, front_end::exemptRadius(sc.planner), sc.planner.r_thr),
                front_end::clipToCircle(ahead_b, wa->second, sc.planner.r_thr), sc.planner.rrt.crossing_clearance)) {
          continue;
        }
        ++c.crossings;
        // A crossing either side has not had a replan cycle to react to, or that has been announced.
        if (t - pb->stamp < 2 * period || t - pa->stamp < 2 * period) continue;
        bool told = false;
        for (const Message& m : messages) {
          told = told || (m.from == a.id && m.target == b.id && m.conflict_path_version == pb->version &&
                          m.stamp <= t + period && (m.kind == PRIORITY_REPLAN_REQUEST || m.kind == PRIORITY_YIELD));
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
  // Uncrossings: a vehicle's new path that no longer crosses a higher-priority path its previous one did.
  auto crossesAt = [&](const front_end::Path2D& own, const front_end::Path2D& other, const Eigen::Vector2d& at,
                       const Eigen::Vector2d& other_at) {
    return front_end::crosses(front_end::clipToAnnulus(front_end::aheadOf(own, at), at,
                                                       front_end::exemptRadius(sc.planner), sc.planner.r_thr),
                              front_end::clipToCircle(front_end::aheadOf(other, other_at), at, sc.planner.r_thr),
                              sc.planner.rrt.crossing_clearance);
  };
  for (const AgentSpec& a : sc.agents) {
    const std::vector<PathSample>& mine = by_agent[a.id];
    for (std::size_t k = 1; k < mine.size(); ++k) {
      const double t = mine[k].stamp;
      const auto wa = where[a.id].find(std::lround(t * 100));
      if (wa == where[a.id].end()) continue;
      for (const AgentSpec& b : sc.agents) {
        if (!front_end::higherPriority(b.priority, b.id, a.priority, a.id)) continue;
        const PathSample* pb = current(b.id, t);
        const auto wb = where[b.id].find(std::lround(t * 100));
        if (pb == nullptr || wb == where[b.id].end() || (wa->second - wb->second).norm() >= sc.planner.d_che) continue;
        if (crossesAt(mine[k - 1].path, pb->path, wa->second, wb->second) &&
            !crossesAt(mine[k].path, pb->path, wa->second, wb->second)) {
          ++c.uncrossed;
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
  EXPECT_EQ(priority.unanswered, 0) << "moments with an unanswered crossing inside r_thr:\n"
                                    << examples << priority.launch.out;
  // The agents met conflicts and uncrossed them.
  EXPECT_GT(priority.uncrossed, 0);

  // The same mission with plain RRT (no path checks): the paths do cross inside r_thr.
  std::ifstream in(kTransition);
  std::stringstream yaml;
  yaml << in.rdbuf() << "planner: {front_end: plain}\n";
  const std::string plain_file = test::makeTempDir("skyswarm-plain") + "/transition-plain.yaml";
  std::ofstream(plain_file) << yaml.str();
  const CrossingCount plain = flyAndCountCrossings(plain_file);
  EXPECT_GT(plain.crossings, 0);
  std::printf(
      "crossing moments inside r_thr: priority %d (unanswered %d, %d uncrossings) of %d checks; plain %d "
      "(unanswered %d) of %d\n",
      priority.crossings, priority.unanswered, priority.uncrossed, priority.checks, plain.crossings, plain.unanswered,
      plain.checks);
}

}  // namespace
}  // namespace swarm
