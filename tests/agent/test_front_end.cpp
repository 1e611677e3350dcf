// The front end on known 2-D maps: RRT* validity, determinism and statuses; the priority rules of Fig. 3 in
// the paper's 3-vehicle crossing; escalation with its bound; no deadlock between equal vehicles.
#include <gtest/gtest.h>

#include <cmath>

#include "agent/front_end/priority_planner.hpp"
#include "tests/agent/front_end_maps.hpp"
#include "tests/agent/synthetic_scan.hpp"

namespace swarm::front_end {
namespace {

using test::box;
using test::KnownMap;

double minObstacleDistance(const KnownMap& m, const Path2D& path) {
  double best = 1e9;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const double len = (path[i] - path[i - 1]).norm();
    for (double s = 0; s <= len; s += 0.05) {
      const Eigen::Vector2d p = path[i - 1] + (path[i] - path[i - 1]) * (s / std::max(len, 1e-9));
      for (const Obstacle& o : m.obstacles) best = std::min(best, o.horizontalDistance(p));
    }
  }
  return best;
}

TEST(PathGeometry, AheadOfKeepsThePartFromTheClosestPointOn) {
  const Path2D path{{0, 0}, {10, 0}, {10, 10}};
  const Path2D mid = aheadOf(path, {5, 1});
  ASSERT_EQ(mid.size(), 3u);
  EXPECT_TRUE(mid[0].isApprox(Eigen::Vector2d(5, 0)));
  EXPECT_TRUE(mid[1].isApprox(Eigen::Vector2d(10, 0)));
  const Path2D corner = aheadOf(path, {11, -1});  // closest to the corner: no zero-length first segment
  ASSERT_EQ(corner.size(), 2u);
  EXPECT_TRUE(corner[0].isApprox(Eigen::Vector2d(10, 0)));
  const Path2D end = aheadOf(path, {10, 12});
  ASSERT_EQ(end.size(), 2u);
  EXPECT_TRUE(end[0].isApprox(Eigen::Vector2d(10, 10)));
  EXPECT_NEAR(pathLength(aheadOf(path, {0, -3})), 20.0, 1e-12);
}

TEST(FrontEnd, PathsNeverCrossKnownObstaclesAndMostSearchesSucceed) {
  config::RrtParams p;
  int solved = 0, solvable = 0;
  const int runs = 40;
  for (int seed = 1; seed <= runs; ++seed) {
    const auto map = test::paperForest(static_cast<std::uint64_t>(seed), 40);
    if (!map->reachable({0, 0}, {40, 0})) continue;
    ++solvable;
    RrtStar rrt(p, static_cast<std::uint64_t>(seed));
    PlanRequest req;
    req.start = {0, 0};
    req.goal = {40, 0};
    req.budget_ms = 1000;
    const PlanResult r = rrt.plan(map->clearance, req);
    if (r.status != PlanStatus::kSolved) continue;
    ++solved;
    ASSERT_GE(r.path.size(), 2u);
    EXPECT_EQ(r.path.front(), req.start);
    EXPECT_EQ(r.path.back(), req.goal);
    for (std::size_t i = 1; i < r.path.size(); ++i) EXPECT_TRUE(map->clearance.segmentFree2D(r.path[i - 1], r.path[i]));
    // Inflated by 0.5 m on 1 m cells: the path keeps clear of every trunk.
    EXPECT_GT(minObstacleDistance(*map, r.path), 0.25) << "seed " << seed;
    EXPECT_LE(pathLength(r.path), r.tree_length + 1e-9);  // shortening never lengthens
  }
  std::printf("solved %d of %d solvable forests (%d fixed seeds)\n", solved, solvable, runs);
  EXPECT_GE(solvable, runs / 2);
  EXPECT_GE(solved, solvable - 1) << "success rate over the solvable ones of " << runs << " fixed forests";
}

TEST(FrontEnd, TheSameSeedGivesTheSamePath) {
  const auto map = test::paperForest(7, 25);
  ASSERT_TRUE(map->reachable({0, 0}, {40, 0}));
  config::RrtParams p;
  p.refine_iterations = 200;
  PlanRequest req;
  req.start = {0, 0};
  req.goal = {40, 0};
  req.budget_ms = 1e6;  // the iteration budget decides, never the clock
  const PlanResult a = RrtStar(p, 11).plan(map->clearance, req);
  const PlanResult b = RrtStar(p, 11).plan(map->clearance, req);
  const PlanResult c = RrtStar(p, 12).plan(map->clearance, req);
  ASSERT_EQ(a.status, PlanStatus::kSolved);
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_NE(a.tree_length, c.tree_length);
}

TEST(FrontEnd, ReportsBlockedStartGoalAndTimeout) {
  KnownMap m({0, 0}, {20, 20}, 0.5, 0.5, {box({10, 10, 2}, {2, 2, 4}), box({16, 10, 2}, {0.5, 20, 4})});
  config::RrtParams p;
  RrtStar rrt(p, 1);
  PlanRequest req;
  req.start = {10, 10};
  req.goal = {2, 2};
  EXPECT_EQ(rrt.plan(m.clearance, req).status, PlanStatus::kStartBlocked);
  // Just inside the inflation (not in the obstacle): the path leads out to the nearest free cell first.
  req.start = {10, 11.3};
  const PlanResult out = rrt.plan(m.clearance, req);
  EXPECT_EQ(out.status, PlanStatus::kSolved);
  EXPECT_TRUE(out.escaped);
  ASSERT_GE(out.path.size(), 3u);
  EXPECT_EQ(out.path[0], req.start);
  EXPECT_TRUE(m.clearance.free2D(out.path[1]));
  EXPECT_LE((out.path[1] - req.start).norm(), p.escape_radius);
  req.start = {2, 2};
  req.goal = {10, 10.5};
  EXPECT_EQ(rrt.plan(m.clearance, req).status, PlanStatus::kGoalBlocked);
  req.goal = {19, 10};  // behind a wall across the whole map
  req.budget_ms = 1e6;  // the iteration budget runs out, not the clock (a sanitizer build is slow)
  const PlanResult r = rrt.plan(m.clearance, req);
  EXPECT_EQ(r.status, PlanStatus::kTimedOut);
  EXPECT_EQ(r.iterations, p.max_iterations);
  EXPECT_TRUE(r.path.empty());
  // Unknown space counts as free: an empty (all unknown) grid is a straight line.
  KnownMap empty({0, 0}, {20, 20}, 0.5, 0.5, {});
  const PlanResult s = rrt.plan(empty.clearance, req);
  EXPECT_EQ(s.status, PlanStatus::kSolved);
  EXPECT_EQ(s.path.size(), 2u);
}

TEST(FrontEnd, PathGeometryClipsToTheCircleAndFindsCrossings) {
  const Path2D p = {{-10, 0}, {10, 0}};
  const std::vector<Segment> in = clipToCircle(p, {0, 0}, 5);
  ASSERT_EQ(in.size(), 1u);
  EXPECT_NEAR(in[0].a.x(), -5, 1e-12);
  EXPECT_NEAR(in[0].b.x(), 5, 1e-12);
  EXPECT_TRUE(clipToCircle(p, {0, 6}, 5).empty());
  const std::vector<Segment> v = {{{0, -1}, {0, 1}}};
  EXPECT_TRUE(crosses(in, v, 0.0));
  const std::vector<Segment> far = {{{7, -1}, {7, 1}}};
  EXPECT_FALSE(crosses(in, far, 0.0));                     // crosses the path, but outside the circle
  EXPECT_TRUE(crosses(in, {{{5.5, -1}, {5.5, 1}}}, 1.0));  // within the clearance
  EXPECT_NEAR(segmentDistance({{0, 0}, {1, 0}}, {{0, 2}, {1, 3}}), 2.0, 1e-12);
}

TEST(FrontEnd, ParallelAndCollinearPathsCloserThanTheClearanceConflict) {
  // The paper's Fig. 8: two vehicles on one line in opposite directions never intersect "strictly" in the
  // middle of their segments, yet they would meet head-on. With the default clearance (two radii and a
  // margin) they conflict, as do parallel paths closer than it; paths farther apart do not.
  const config::PlannerParams params;
  ASSERT_GE(params.rrt.crossing_clearance, 2 * 0.25);
  const PriorityPlanner planner(params, 1);
  auto conflicts = [&](const Path2D& mine, const Path2D& theirs) {
    const std::vector<PeerPath> peers = {{1, 1, theirs.front(), theirs, 1}};
    return !planner.conflicts(2, 2, mine.front(), mine, peers).empty();
  };
  EXPECT_TRUE(conflicts({{0, 0}, {10, 0}}, {{9, 0}, {0, 0}}));        // collinear, head-on
  EXPECT_TRUE(conflicts({{0, 0}, {10, 0}}, {{3, 0}, {8, 0}}));        // collinear, overlapping
  EXPECT_TRUE(conflicts({{0, 0}, {10, 0}}, {{4, 0.6}, {-3, 0.6}}));   // parallel, 0.6 m apart
  EXPECT_FALSE(conflicts({{0, 0}, {10, 0}}, {{4, 1.5}, {-3, 1.5}}));  // parallel, 1.5 m apart
  EXPECT_TRUE(conflicts({{0, 0}, {10, 0}}, {{2, 3}, {2, -3}}));       // a plain crossing
  EXPECT_FALSE(conflicts({{0, 0}, {10, 0}}, {{8, 3}, {8, -3}}));      // ... but outside r_thr
}

// The paper's 3-vehicle crossing (Figs. 3 and 7): three vehicles side by side whose straight lines cross
// within r_thr of each other; priorities 1 > 2 > 3.
struct Crossing {
  std::vector<Eigen::Vector2d> start = {{0, -2}, {0, 0}, {0, 2}};
  std::vector<Eigen::Vector2d> goal = {{9, 2.5}, {9, 0}, {9, -2.5}};
};

std::vector<PeerPath> planCrossing(const std::string& mode, const KnownMap& m, std::vector<PriorityDecision>* out) {
  config::PlannerParams params;
  params.front_end = mode;
  params.frontend_budget_ms = 1000;
  const Crossing c;
  std::vector<PeerPath> peers;
  for (int i = 0; i < 3; ++i) {
    PriorityPlanner planner(params, 100 + static_cast<std::uint64_t>(i));
    PriorityDecision d =
        planner.plan(m.clearance, static_cast<std::uint32_t>(i + 1), i + 1, c.start[i], c.goal[i], peers, 0.0);
    EXPECT_EQ(d.plan.status, PlanStatus::kSolved) << mode << " vehicle " << i + 1;
    peers.push_back({static_cast<std::uint32_t>(i + 1), i + 1, c.start[i], d.plan.path, 1});
    if (out != nullptr) out->push_back(d);
  }
  return peers;
}

bool crossesHigherInside(const config::PlannerParams& params, const std::vector<PeerPath>& paths, std::size_t i) {
  const std::vector<Segment> own = clipToCircle(paths[i].path, paths[i].position, params.r_thr);
  for (std::size_t j = 0; j < i; ++j) {
    if (crosses(own, clipToCircle(paths[j].path, paths[i].position, params.r_thr), 0.0)) return true;
  }
  return false;
}

TEST(FrontEnd, PriorityModeUncrossesHigherPriorityPathsInsideRthrWherePlainRrtCrosses) {
  KnownMap m({-6, -8}, {14, 8}, 0.5, 0.5, {});
  const config::PlannerParams params;
  std::vector<PriorityDecision> decisions;
  const std::vector<PeerPath> prio = planCrossing("priority", m, &decisions);
  const std::vector<PeerPath> plain = planCrossing("plain", m, nullptr);
  for (std::size_t i = 1; i < 3; ++i) {
    EXPECT_FALSE(crossesHigherInside(params, prio, i)) << "priority mode, vehicle " << i + 1;
    EXPECT_TRUE(decisions[i].conflict) << "the set-up must produce a conflict for vehicle " << i + 1;
    EXPECT_TRUE(decisions[i].resolved);
    EXPECT_GE(decisions[i].searches, 2);
  }
  EXPECT_FALSE(decisions[0].conflict);  // the highest priority never checks
  EXPECT_TRUE(crossesHigherInside(params, plain, 1) || crossesHigherInside(params, plain, 2)) << "plain RRT crosses";
}

TEST(FrontEnd, PlainRrtReturnsTheTreesFirstPathUnshortenedWhereRrtStarShortensIt) {
  int shorter = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const auto m = test::paperForest(seed, 40);
    if (!m->reachable({0, 0}, {40, 0})) continue;
    config::RrtParams params;
    RrtStar plain(params, seed, RrtStar::Variant::kRrt), star(params, seed);
    PlanRequest req;
    req.start = {0, 0};
    req.goal = {40, 0};
    req.budget_ms = 1000;
    const PlanResult p = plain.plan(m->clearance, req), s = star.plan(m->clearance, req);
    ASSERT_EQ(p.status, PlanStatus::kSolved) << "seed " << seed;
    ASSERT_EQ(s.status, PlanStatus::kSolved) << "seed " << seed;
    EXPECT_DOUBLE_EQ(pathLength(p.path), p.tree_length) << "the tree's own path, seed " << seed;
    for (std::size_t i = 1; i < p.path.size(); ++i) {
      EXPECT_LE((p.path[i] - p.path[i - 1]).norm(), params.step + 1e-9) << "tree edges, seed " << seed;
      EXPECT_TRUE(m->clearance.segmentFree2D(p.path[i - 1], p.path[i])) << "seed " << seed;
    }
    shorter += pathLength(s.path) < pathLength(p.path);
  }
  EXPECT_GE(shorter, 5) << "rewiring and shortening make RRT*'s paths shorter on most forests";
}

TEST(FrontEnd, AnUnresolvableConflictEscalatesABoundedNumberOfTimesThenYields) {
  // A corridor 3 m wide along x; the higher-priority vehicle's path cuts across it 3 m ahead.
  KnownMap m({-4, -6}, {16, 6}, 0.5, 0.25, {box({6, 2.5, 2}, {20, 1, 4}), box({6, -2.5, 2}, {20, 1, 4})});
  config::PlannerParams params;
  params.frontend_budget_ms = 200;
  params.rrt.max_iterations = 500;
  PriorityPlanner planner(params, 5);
  const std::vector<PeerPath> peers = {{1, 1, {3, -1.5}, {{3, -1.8}, {3, 1.8}}, 7}};
  std::vector<PriorityDecision> d;
  for (int round = 0; round < 12; ++round) {
    d.push_back(planner.plan(m.clearance, 2, 2, {0, 0}, {12, 0}, peers, 1.0 * round));
  }
  int requests = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(d[i].plan.status, PlanStatus::kSolved);  // it always has a path to fly
    EXPECT_TRUE(d[i].conflict);
    EXPECT_FALSE(d[i].resolved);
    if (d[i].ask_replan) {
      ++requests;
      EXPECT_EQ(*d[i].ask_replan, 1u);
      EXPECT_EQ(d[i].conflict_path_version, 7u);
      EXPECT_EQ(d[i].escalation, static_cast<std::uint32_t>(requests));
    }
  }
  EXPECT_EQ(requests, params.rrt.max_escalations);
  // One request per escalation interval (2 s; rounds are 1 s apart): waiting in between, then yielding.
  EXPECT_TRUE(d[0].ask_replan.has_value());
  EXPECT_FALSE(d[1].ask_replan.has_value());
  EXPECT_NE(d[1].reason.find("waiting for agent 1"), std::string::npos) << d[1].reason;
  ASSERT_TRUE(d.back().yielding_to.has_value());
  EXPECT_EQ(*d.back().yielding_to, 1u);
  EXPECT_NE(d.back().reason.find("yielding to agent 1"), std::string::npos) << d.back().reason;
  // The higher-priority vehicle serving the request leaves the requester's path inside its r_thr alone.
  PriorityPlanner higher(params, 6);
  const PeerPath requester{2, 2, {0, 0}, d.back().plan.path, 3};
  const PriorityDecision served =
      higher.plan(m.clearance, 1, 1, {3, -0.9}, {3, 0.9}, {requester}, 0.0, nullptr, &requester);
  EXPECT_EQ(served.plan.status, PlanStatus::kSolved);
}

TEST(FrontEnd, TwoEqualVehiclesHeadOnNeverDeadlock) {
  KnownMap m({-4, -6}, {16, 6}, 0.5, 0.5, {});
  config::PlannerParams params;
  params.frontend_budget_ms = 200;
  PriorityPlanner a(params, 1), b(params, 2);
  // Same priority number: the tie goes to the smaller id, so exactly one of them defers.
  // Their straight lines cross at (2, 0.5), inside r_thr of both.
  std::vector<PeerPath> paths = {{1, 5, {0, 0}, {}, 0}, {2, 5, {4, 0}, {}, 0}};
  int b_conflicts = 0;
  for (int round = 0; round < 10; ++round) {
    const PriorityDecision da = a.plan(m.clearance, 1, 5, {0, 0}, {4, 1}, {paths[1]}, round);
    const PriorityDecision db = b.plan(m.clearance, 2, 5, {4, 0}, {0, 1}, {paths[0]}, round);
    b_conflicts += db.conflict;
    ASSERT_EQ(da.plan.status, PlanStatus::kSolved);
    ASSERT_EQ(db.plan.status, PlanStatus::kSolved);
    EXPECT_FALSE(da.conflict);  // agent 1 outranks agent 2: it never checks
    EXPECT_FALSE(da.ask_replan.has_value());
    EXPECT_FALSE(db.yielding_to && da.yielding_to);
    paths[0].path = da.plan.path;
    paths[0].version++;
    paths[1].path = db.plan.path;
    paths[1].version++;
  }
  EXPECT_GT(b_conflicts, 0) << "the set-up must make agent 2 defer, or the test proves nothing";
}

}  // namespace
}  // namespace swarm::front_end
