// The agent's planning pipeline (agent/planning/agent_planner) on known 2-D maps, without DDS: the first path
// and trajectory, the back end's replan rate, re-plan requests and their answers, the paper's crossing rules
// (uncrossing a higher-priority path inside r_thr, escalating and yielding where that is impossible), re-planning
// around a newly seen obstacle, and plain mode ignoring peers' paths.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "agent/front_end/path_geometry.hpp"
#include "agent/planning/agent_planner.hpp"
#include "tests/agent/front_end_maps.hpp"
#include "tests/agent/synthetic_scan.hpp"

namespace swarm::planning {
namespace {

using test::box;
using test::KnownMap;

// RRT*'s iteration count and the optimiser's evaluation count decide, never the clock.
config::PlannerParams deterministic() {
  config::PlannerParams p;
  p.frontend_budget_ms = 1000.0;
  p.optimizer.max_time_ms = 1e4;
  return p;
}

front_end::Path2D xy(const std::vector<Eigen::Vector3d>& waypoints) {
  front_end::Path2D out;
  for (const Eigen::Vector3d& w : waypoints) out.push_back(w.head<2>());
  return out;
}

// Whether `own` (flown from `centre`) crosses `other` inside the circle of radius r_thr around `centre`.
bool crossesInside(const front_end::Path2D& own, const Eigen::Vector2d& centre, const front_end::Path2D& other,
                   double r_thr) {
  return front_end::crosses(front_end::clipToCircle(own, centre, r_thr), front_end::clipToCircle(other, centre, r_thr),
                            0.0);
}

// A peer the agent has heard from, with a shared path (no trajectory yet: the back end sees it where it is).
PeerState peerWithPath(std::uint32_t id, int priority, const std::vector<Eigen::Vector3d>& waypoints,
                       std::uint32_t version) {
  PeerState p;
  p.id = id;
  p.priority = priority;
  p.stamp = 0.0;
  p.position = waypoints.front();
  p.path.version = version;
  p.path.priority = priority;
  p.path.altitude = waypoints.front().z();
  p.path.waypoints = waypoints;
  p.path.goal = waypoints.back();
  return p;
}

int count(const PlanningOutput& out, PriorityKind kind) {
  return static_cast<int>(std::count_if(out.messages.begin(), out.messages.end(),
                                        [&](const PriorityMessage& m) { return m.kind == kind; }));
}

const PriorityMessage* find(const PlanningOutput& out, PriorityKind kind) {
  for (const PriorityMessage& m : out.messages) {
    if (m.kind == kind) return &m;
  }
  return nullptr;
}

// One agent whose controller tracks its trajectory perfectly (or, with `hold`, hovers at its start), with the
// peers and the messages it has received.
struct Flyer {
  AgentPlanner planner;
  Eigen::Vector3d start;
  bool hold = false;
  std::vector<PeerState> peers;
  std::vector<PriorityMessage> inbox;

  Flyer(const config::PlannerParams& params, const AgentGoal& me, const Eigen::Vector3d& from, std::uint64_t seed)
      : planner(params, me, seed), start(from) {}

  PlanningOutput step(double t, const mapping::Clearance& map, bool map_updated, bool active = true) {
    const UniformBSpline* s = planner.trajectory();
    PlanningInput in;
    in.time = t;
    in.position = s != nullptr && !hold ? s->evaluate(t) : start;
    in.velocity = s != nullptr && !hold ? s->evaluate(t, 1) : Eigen::Vector3d::Zero();
    in.active = active;
    in.following = true;
    in.map_updated = map_updated;
    in.map = &map;
    for (PeerState& p : peers) p.stamp = t;  // their poses are fresh
    in.peers = &peers;
    in.messages = &inbox;
    PlanningOutput out = planner.step(in);
    inbox.clear();
    return out;
  }
};

TEST(AgentPlanner, TheFirstStepOfAnActiveMissionGivesAPathATrajectoryAndAHeartbeat) {
  KnownMap m({-4, -8}, {20, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  const AgentGoal me{2, 3, {12, 1, 1.5}};
  const Eigen::Vector3d start(0, 0, 1.0);  // below the goal's altitude
  Flyer f(params, me, start, 11);
  const PlanningOutput out = f.step(0.0, m.clearance, true);

  ASSERT_TRUE(out.path.has_value());
  const SharedPath& p = *out.path;
  EXPECT_EQ(p.version, 1u);
  EXPECT_EQ(p.priority, me.priority);
  ASSERT_GE(p.waypoints.size(), 2u);
  EXPECT_LT((p.waypoints.front().head<2>() - start.head<2>()).norm(), 1e-9);
  EXPECT_EQ(p.waypoints.back(), me.goal);
  EXPECT_EQ(p.goal, me.goal);
  EXPECT_TRUE(p.reaches_goal);
  EXPECT_DOUBLE_EQ(p.altitude, me.goal.z());
  for (const Eigen::Vector3d& w : p.waypoints) EXPECT_DOUBLE_EQ(w.z(), me.goal.z());
  EXPECT_EQ(f.planner.path().version, 1u);
  EXPECT_GE(out.frontend_ms, 0.0);

  ASSERT_TRUE(out.trajectory.has_value());
  EXPECT_EQ(out.trajectory->version, 1u);
  EXPECT_EQ(out.trajectory->path_version, 1u);
  EXPECT_FALSE(out.trajectory->emergency);
  EXPECT_TRUE(out.safe);
  EXPECT_GE(out.backend_ms, 0.0);
  ASSERT_NE(f.planner.trajectory(), nullptr);
  EXPECT_LT((out.trajectory->spline.evaluate(0.0) - start).norm(), 1e-9) << "it starts where the vehicle is";
  EXPECT_EQ(out.trajectory->spline.controlPoints(), f.planner.trajectory()->controlPoints());

  ASSERT_EQ(count(out, PriorityKind::kHeartbeat), 1);
  const PriorityMessage& h = *find(out, PriorityKind::kHeartbeat);
  EXPECT_EQ(h.from, me.id);
  EXPECT_EQ(h.level, me.priority);
  EXPECT_EQ(h.target, 0u);
}

TEST(AgentPlanner, NothingIsPlannedWithoutAnActiveMissionOrAMap) {
  KnownMap m({-4, -8}, {20, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  const AgentGoal me{2, 2, {12, 0, 1.5}};
  {
    Flyer f(params, me, {0, 0, 1.5}, 11);
    const PlanningOutput out = f.step(0.0, m.clearance, true, /*active=*/false);
    EXPECT_FALSE(out.path.has_value());
    EXPECT_FALSE(out.trajectory.has_value());
    EXPECT_EQ(f.planner.trajectory(), nullptr);
    EXPECT_EQ(f.planner.path().version, 0u);
    // The map seen while inactive counts: once the mission is active it plans.
    const PlanningOutput later = f.step(0.1, m.clearance, false, true);
    ASSERT_TRUE(later.path.has_value());
    EXPECT_EQ(later.path->version, 1u);
    EXPECT_TRUE(later.trajectory.has_value());
  }
  {
    Flyer f(params, me, {0, 0, 1.5}, 11);
    const PlanningOutput out = f.step(0.0, m.clearance, /*map_updated=*/false, true);  // no scan yet
    EXPECT_FALSE(out.path.has_value());
    EXPECT_FALSE(out.trajectory.has_value());
    EXPECT_EQ(f.planner.trajectory(), nullptr);
  }
}

TEST(AgentPlanner, TheBackEndRunsAtTheReplanRate) {
  KnownMap m({-4, -8}, {20, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  ASSERT_DOUBLE_EQ(params.replan_rate_hz, 2.0);
  Flyer f(params, {2, 2, {12, 0, 1.5}}, {0, 0, 1.5}, 11);
  std::vector<SharedTrajectory> trajectories;
  int paths = 0;
  for (int i = 0; i < 200; ++i) {  // 2 s in steps of 0.01 s
    const PlanningOutput out = f.step(0.01 * i, m.clearance, i == 0);
    paths += out.path.has_value();
    if (out.trajectory) trajectories.push_back(*out.trajectory);
  }
  EXPECT_EQ(paths, 1);
  ASSERT_EQ(trajectories.size(), 4u);
  for (std::size_t k = 0; k < trajectories.size(); ++k) {
    EXPECT_EQ(trajectories[k].version, k + 1);
    EXPECT_NEAR(trajectories[k].stamp, 0.5 * k, 1e-9);
    EXPECT_EQ(trajectories[k].path_version, 1u);
    EXPECT_FALSE(trajectories[k].emergency);
  }
  EXPECT_GT(f.planner.trajectory()->evaluate(2.0).x(), 0.3) << "and it flies";
}

TEST(AgentPlanner, TheBackEndRunsAtTheAgentsOwnPhase) {
  // A swarm's agents replan at different ticks (replan_offset), so that in lockstep no two commit against
  // each other's previous trajectory. The first run follows the first path at once; then the slots.
  KnownMap m({-4, -8}, {20, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  Flyer f(params, {2, 2, {12, 0, 1.5}, 0.23}, {0, 0, 1.5}, 11);
  std::vector<double> stamps;
  for (int i = 0; i < 250; ++i) {
    const PlanningOutput out = f.step(0.01 * i, m.clearance, i == 0);
    if (out.trajectory) stamps.push_back(out.trajectory->stamp);
  }
  ASSERT_EQ(stamps.size(), 5u);
  EXPECT_NEAR(stamps[0], 0.0, 1e-9);
  for (std::size_t k = 1; k < stamps.size(); ++k) EXPECT_NEAR(stamps[k], 0.23 + 0.5 * static_cast<double>(k), 1e-9);
}

// Our trajectory (committed at the 0.5 s slot) runs along +x; a peer's new one sits on our line 2 m ahead and
// arrives at 0.61 s. Check-recheck decides who moves: the agent that committed later, or at the same tick the
// lower-priority one, or whoever is not braking.
struct Recheck {
  bool replanned;
  std::string log;
};
Recheck recheck(double peer_commit, int peer_priority, bool peer_braking) {
  KnownMap m({-4, -8}, {20, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  Flyer f(params, {2, 2, {12, 0, 1.5}}, {0, 0, 1.5}, 11);
  f.peers.push_back({});
  f.peers[0].id = 1;
  f.peers[0].priority = peer_priority;
  f.peers[0].position = Eigen::Vector3d(0, 6, 1.5);
  for (int i = 0; i <= 60; ++i) f.step(0.01 * i, m.clearance, i == 0);  // first run at 0, slot at 0.5
  SharedTrajectory t;
  t.version = 1;
  t.spline =
      UniformBSpline(std::vector<Eigen::Vector3d>(6, Eigen::Vector3d(2.5, 0, 1.5)), 6, 0.0, params.knot_interval);
  t.stamp = peer_commit;
  t.emergency = peer_braking;
  f.peers[0].trajectory = t;
  f.peers[0].position = Eigen::Vector3d(2.5, 0, 1.5);
  const PlanningOutput out = f.step(0.61, m.clearance, false);
  EXPECT_NE(out.log.find("agent 1's new trajectory comes within"), std::string::npos) << out.log;
  // The same version again is no news.
  const PlanningOutput next = f.step(0.62, m.clearance, false);
  EXPECT_EQ(next.log.find("new trajectory"), std::string::npos) << next.log;
  return {out.trajectory.has_value(), out.log};
}

TEST(AgentPlanner, ANewPeerTrajectoryThatComesTooCloseIsRecheckedAndTheRightAgentReplansAtOnce) {
  // Committed before ours but late to arrive (ours never saw it): ours to fix, before the slot at 1.0 s.
  EXPECT_TRUE(recheck(0.45, 1, false).replanned);
  EXPECT_TRUE(recheck(0.45, 3, false).replanned);
  // Committed after ours: the peer re-plans when ours reaches it; we keep ours and say so.
  const Recheck after = recheck(0.6, 1, false);
  EXPECT_FALSE(after.replanned);
  EXPECT_NE(after.log.find("committed after ours: agent 1 re-plans"), std::string::npos) << after.log;
  // Committed at the same tick: the lower-priority agent of the two (we are priority 2).
  EXPECT_TRUE(recheck(0.5, 1, false).replanned);
  EXPECT_FALSE(recheck(0.5, 3, false).replanned);
  // A braking peer cannot move out of the way.
  EXPECT_TRUE(recheck(0.6, 3, true).replanned);
}

// A peer that stopped sharing trajectories (or whose newer ones are late) but whose poses go on: once its
// last trajectory is older than the timeout and the pose is off it, the peer is kept clear of where it is.
TEST(AgentPlanner, APeerWhosePoseLeftItsOldTrajectoryIsKeptClearOfWhereItIs) {
  KnownMap m({-4, -8}, {20, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  Flyer f(params, {2, 2, {12, 0, 1.5}}, {0, 0, 1.5}, 11);
  f.peers.push_back({});
  f.peers[0].id = 1;
  f.peers[0].priority = 1;
  SharedTrajectory t;  // it said it would hover 6 m off our line
  t.version = 1;
  t.spline = UniformBSpline(std::vector<Eigen::Vector3d>(6, Eigen::Vector3d(8, 6, 1.5)), 6, 0.0, params.knot_interval);
  t.stamp = 0.0;
  f.peers[0].trajectory = t;
  f.peers[0].position = Eigen::Vector3d(8, 6, 1.5);
  f.peers[0].stamp = 0.0;
  std::string log;
  const UniformBSpline* ours = nullptr;
  for (int i = 0; i <= 400; ++i) {
    const double time = 0.01 * i;
    // From 1 s on it flies onto our line and parks 8 m ahead of our start, saying nothing new.
    if (time >= 1.0) f.peers[0].position = Eigen::Vector3d(8, std::max(0.0, 6.0 - 3.0 * (time - 1.0)), 1.5);
    f.peers[0].stamp = time;
    const PlanningOutput out = f.step(time, m.clearance, i == 0);
    log += out.log + "\n";
    ours = f.planner.trajectory();
  }
  EXPECT_NE(log.find("agent 1's trajectory is"), std::string::npos) << log;
  EXPECT_NE(log.find("keeping clear of where it is"), std::string::npos) << log;
  ASSERT_NE(ours, nullptr);
  // Our trajectory from now on keeps d_uav from where the peer is (not from where its old trajectory said).
  double closest = 1e9;
  for (double time = 4.0; time <= ours->endTime(); time += 0.05) {
    closest = std::min(closest, (ours->evaluate(time) - Eigen::Vector3d(8, 0, 1.5)).norm());
  }
  EXPECT_GE(closest, params.d_uav) << log;
  EXPECT_EQ(f.planner.peersOffTrajectory(), std::vector<std::uint32_t>({1}));
  // Then it shares a trajectory again (a restarted peer's first one, say): it is off the list at once, though
  // the check of an old trajectory never runs on a fresh one.
  t.version = 2;
  t.stamp = 4.01;
  t.spline =
      UniformBSpline(std::vector<Eigen::Vector3d>(6, Eigen::Vector3d(8, 0, 1.5)), 6, t.stamp, params.knot_interval);
  f.peers[0].trajectory = t;
  f.peers[0].stamp = t.stamp;
  f.step(t.stamp, m.clearance, false);
  EXPECT_TRUE(f.planner.peersOffTrajectory().empty());
}

// A peer the world counts out (its agent died) no longer flies its trajectory: we keep clear of its last pose
// by as far as it can drift before the world's failsafe hover, re-plan at once, and its path binds no one.
TEST(AgentPlanner, APeerThatGoesDownIsKeptClearOfWhereItCanDrift) {
  KnownMap m({-4, -8}, {20, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  Flyer f(params, {2, 2, {12, 0, 1.5}}, {0, 0, 1.5}, 11);
  f.peers.push_back({});
  PeerState& peer = f.peers[0];
  peer.id = 1;
  peer.priority = 1;
  peer.position = Eigen::Vector3d(3.5, 0.6, 1.5);  // just off our line ahead, crossing it
  peer.velocity = Eigen::Vector3d(0, -1, 0);
  SharedTrajectory t;  // it said it would be gone by the time we get there
  t.version = 1;
  t.spline = UniformBSpline(std::vector<Eigen::Vector3d>(6, Eigen::Vector3d(6, -8, 1.5)), 6, 0.0, params.knot_interval);
  t.stamp = 0.0;
  peer.trajectory = t;
  for (int i = 0; i <= 40; ++i) f.step(0.01 * i, m.clearance, i == 0);
  peer.live = false;
  const PlanningOutput out = f.step(0.41, m.clearance, false);
  EXPECT_NE(out.log.find("agent 1 is down"), std::string::npos) << out.log;
  EXPECT_TRUE(out.trajectory.has_value()) << "no re-plan at once";
  const UniformBSpline* ours = f.planner.trajectory();
  ASSERT_NE(ours, nullptr);
  // It kept its last command for 0.6 s (the failsafe timeout and a tick): on at 1 m/s to 0.6 m further, onto
  // our line, give or take a_max 3 m/s^2 for as long (0.54 m); the world's failsafe holds it there. Kept clear
  // of that spot by d_uav, the margin and that 0.54 m. (Planned against its last trajectory instead, we pass
  // 0.99 m from its last pose.)
  const Eigen::Vector3d hold = peer.position + peer.velocity * 0.6;
  double closest = 1e9;
  for (double time = 0.41; time <= ours->endTime(); time += 0.05) {
    closest = std::min(closest, (ours->evaluate(time) - hold).norm());
  }
  EXPECT_GE(closest, params.d_uav + params.optimizer.peer_margin + 0.54 - 0.05) << out.log;
}

TEST(AgentPlanner, AReplanRequestForThisAgentIsAnsweredWithTheNewPathVersion) {
  KnownMap m({-4, -8}, {20, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  Flyer f(params, {2, 2, {12, 1, 1.5}}, {0, 0, 1.5}, 11);
  // A lower-priority peer whose path crosses ours 4 m ahead.
  f.peers = {peerWithPath(3, 3, {{4, -3, 1.5}, {4, 3, 1.5}}, 1)};
  ASSERT_TRUE(f.step(0.0, m.clearance, true).path.has_value());

  PriorityMessage other;
  other.from = 3;
  other.level = 3;
  other.kind = PriorityKind::kReplanRequest;
  other.target = 9;  // someone else
  other.conflict_path_version = 1;
  other.escalation = 1;
  f.inbox = {other};
  const PlanningOutput ignored = f.step(0.1, m.clearance, false);
  EXPECT_FALSE(ignored.path.has_value());
  EXPECT_LT(ignored.frontend_ms, 0.0) << "the front end must not run for a request to another agent";
  EXPECT_EQ(count(ignored, PriorityKind::kReplanDone), 0);

  PriorityMessage mine = other;
  mine.target = 2;
  f.inbox = {mine};
  const PlanningOutput out = f.step(0.2, m.clearance, false);  // before the replan period is over
  EXPECT_GE(out.frontend_ms, 0.0);
  ASSERT_TRUE(out.path.has_value());
  EXPECT_EQ(out.path->version, 2u);
  ASSERT_EQ(count(out, PriorityKind::kReplanDone), 1);
  const PriorityMessage& done = *find(out, PriorityKind::kReplanDone);
  EXPECT_EQ(done.target, 3u);
  EXPECT_EQ(done.from, 2u);
  EXPECT_EQ(done.conflict_path_version, 2u);
  // The new path leaves the requester's path inside r_thr alone, and the back end follows it at once.
  EXPECT_FALSE(crossesInside(xy(out.path->waypoints), out.path->waypoints.front().head<2>(),
                             xy(f.peers[0].path.waypoints), params.r_thr));
  ASSERT_TRUE(out.trajectory.has_value());
  EXPECT_EQ(out.trajectory->path_version, 2u);

  // Answered once: the next steps do not answer again.
  const PlanningOutput next = f.step(0.3, m.clearance, false);
  EXPECT_EQ(count(next, PriorityKind::kReplanDone), 0);
  EXPECT_FALSE(next.path.has_value());
}

// The paper's 3-vehicle crossing (Figs. 3 and 7): priorities 1 > 2 > 3, straight lines crossing within r_thr.
const std::vector<Eigen::Vector3d> kCrossStart = {{0, -2, 1.5}, {0, 0, 1.5}, {0, 2, 1.5}};
const std::vector<Eigen::Vector3d> kCrossGoal = {{9, 2.5, 1.5}, {9, 0, 1.5}, {9, -2.5, 1.5}};

TEST(AgentPlanner, ALowerPriorityAgentUncrossesTheHigherPriorityPathsInsideRthr) {
  KnownMap m({-6, -8}, {14, 8}, 0.5, 0.5, {});
  const config::PlannerParams params = deterministic();
  const PeerState one = peerWithPath(1, 1, {kCrossStart[0], kCrossGoal[0]}, 1);
  ASSERT_TRUE(crossesInside(xy({kCrossStart[1], kCrossGoal[1]}), kCrossStart[1].head<2>(), xy(one.path.waypoints),
                            params.r_thr))
      << "the set-up must make agent 2's straight line cross agent 1's path inside r_thr";

  Flyer two(params, {2, 2, kCrossGoal[1]}, kCrossStart[1], 102);
  two.peers = {one};
  const PlanningOutput o2 = two.step(0.0, m.clearance, true);
  ASSERT_TRUE(o2.path.has_value());
  EXPECT_FALSE(crossesInside(xy(o2.path->waypoints), kCrossStart[1].head<2>(), xy(one.path.waypoints), params.r_thr));
  EXPECT_NE(o2.log.find("uncrossed the path of agent 1"), std::string::npos) << o2.log;
  EXPECT_EQ(o2.path->waypoints.back(), kCrossGoal[1]);
  EXPECT_EQ(count(o2, PriorityKind::kReplanRequest) + count(o2, PriorityKind::kYield), 0);
  EXPECT_EQ(two.planner.detail(), "");

  PeerState two_shared = peerWithPath(2, 2, o2.path->waypoints, o2.path->version);
  two_shared.position = kCrossStart[1];
  Flyer three(params, {3, 3, kCrossGoal[2]}, kCrossStart[2], 103);
  three.peers = {one, two_shared};
  ASSERT_TRUE(crossesInside(xy({kCrossStart[2], kCrossGoal[2]}), kCrossStart[2].head<2>(), xy(one.path.waypoints),
                            params.r_thr));
  const PlanningOutput o3 = three.step(0.0, m.clearance, true);
  ASSERT_TRUE(o3.path.has_value());
  for (const PeerState& p : three.peers) {
    EXPECT_FALSE(crossesInside(xy(o3.path->waypoints), kCrossStart[2].head<2>(), xy(p.path.waypoints), params.r_thr))
        << "agent 3's path crosses agent " << p.id << "'s inside r_thr";
  }
  EXPECT_EQ(count(o3, PriorityKind::kReplanRequest) + count(o3, PriorityKind::kYield), 0);

  // Checked against these path versions: no new front-end run while they stay the same.
  const PlanningOutput again = two.step(0.6, m.clearance, false);
  EXPECT_FALSE(again.path.has_value());
  EXPECT_LT(again.frontend_ms, 0.0);
}

// A corridor 3 m wide along x; the higher-priority agent 1's path cuts across it 3 m ahead of agent 2.
struct Corridor {
  KnownMap map{{-4, -6}, {16, 6}, 0.5, 0.25, {box({6, 2.5, 2}, {20, 1, 4}), box({6, -2.5, 2}, {20, 1, 4})}};
  PeerState one = peerWithPath(1, 1, {{3, -1.8, 1.5}, {3, 1.8, 1.5}}, 7);
  static config::PlannerParams params() {
    config::PlannerParams p = deterministic();
    p.rrt.max_iterations = 500;  // each hopeless search ends on its iteration count
    return p;
  }
};

TEST(AgentPlanner, AnUnresolvableCrossingIsEscalatedMaxEscalationsTimesThenYielded) {
  const Corridor c;
  const config::PlannerParams params = Corridor::params();
  Flyer f(params, {2, 2, {12, 0, 1.5}}, {0, 0, 1.5}, 5);
  f.hold = true;  // hovering at the start: the conflict stays the same
  f.peers = {c.one};
  std::vector<PriorityMessage> requests;
  double t = 0.0;
  for (int round = 0; round < params.rrt.max_escalations; ++round, t += params.rrt.escalation_interval + 0.1) {
    const PlanningOutput out = f.step(t, c.map.clearance, round == 0);
    ASSERT_EQ(count(out, PriorityKind::kReplanRequest), 1) << "round " << round << ": " << out.log;
    EXPECT_EQ(count(out, PriorityKind::kYield), 0);
    requests.push_back(*find(out, PriorityKind::kReplanRequest));
    EXPECT_NE(f.planner.detail().find("asked it to re-plan"), std::string::npos) << f.planner.detail();
    // Within the escalation interval it waits instead of asking again.
    const PlanningOutput wait = f.step(t + 1.0, c.map.clearance, false);
    EXPECT_EQ(count(wait, PriorityKind::kReplanRequest), 0) << "round " << round;
  }
  for (std::size_t k = 0; k < requests.size(); ++k) {
    EXPECT_EQ(requests[k].from, 2u);
    EXPECT_EQ(requests[k].target, 1u);
    EXPECT_EQ(requests[k].conflict_path_version, 7u);
    EXPECT_EQ(requests[k].escalation, k + 1);
  }
  const PlanningOutput out = f.step(t, c.map.clearance, false);
  EXPECT_EQ(count(out, PriorityKind::kReplanRequest), 0);
  ASSERT_EQ(count(out, PriorityKind::kYield), 1) << out.log;
  EXPECT_EQ(find(out, PriorityKind::kYield)->target, 1u);
  EXPECT_NE(f.planner.detail().find("yielding to agent 1"), std::string::npos) << f.planner.detail();
  // It still has a path to fly (the crossing one: the back end keeps the two apart in time).
  EXPECT_GE(f.planner.path().waypoints.size(), 2u);
  EXPECT_EQ(f.planner.path().waypoints.back(), Eigen::Vector3d(12, 0, 1.5));
}

TEST(AgentPlanner, WhenTheAskedPeerReplansTheConflictIsCheckedAgainAtOnce) {
  Corridor c;
  const config::PlannerParams params = Corridor::params();
  Flyer f(params, {2, 2, {12, 0, 1.5}}, {0, 0, 1.5}, 5);
  f.hold = true;
  f.peers = {c.one};
  ASSERT_EQ(count(f.step(0.0, c.map.clearance, true), PriorityKind::kReplanRequest), 1);
  // Agent 1 answers with a path out of agent 2's way (version 8), well before the escalation interval.
  f.peers[0].path.waypoints = {{14, -1.8, 1.5}, {14, 1.8, 1.5}};
  f.peers[0].path.version = 8;
  const PlanningOutput out = f.step(0.6, c.map.clearance, false);
  EXPECT_GE(out.frontend_ms, 0.0) << "the peer's new path must trigger the front end";
  EXPECT_NE(out.log.find("agent 1 has a new path"), std::string::npos) << out.log;
  EXPECT_EQ(count(out, PriorityKind::kReplanRequest) + count(out, PriorityKind::kYield), 0);
  EXPECT_EQ(f.planner.detail(), "");
}

TEST(AgentPlanner, ANewlySeenObstacleOnThePathTriggersAPathAroundIt) {
  const config::PlannerParams params = deterministic();
  KnownMap open({-4, -8}, {20, 8}, 0.5, 0.5, {});
  KnownMap walled({-4, -8}, {20, 8}, 0.5, 0.5, {box({6, 0, 2}, {1, 4, 4})});
  const Eigen::Vector3d start(0, 0, 1.5), goal(12, 0, 1.5);
  ASSERT_FALSE(walled.clearance.segmentFree2D(start.head<2>(), goal.head<2>()));
  Flyer f(params, {2, 2, goal}, start, 11);
  const PlanningOutput first = f.step(0.0, open.clearance, true);
  ASSERT_TRUE(first.path.has_value());
  EXPECT_EQ(first.path->waypoints.size(), 2u) << "an open map gives the straight line";
  for (int i = 1; i < 100; ++i) EXPECT_FALSE(f.step(0.01 * i, open.clearance, false).path.has_value());

  // The wall is seen at t = 1 s.
  std::optional<SharedPath> next;
  std::string log;
  for (int i = 100; i < 150 && !next; ++i) {
    const PlanningOutput out = f.step(0.01 * i, walled.clearance, i == 100);
    next = out.path;
    log = out.log;
  }
  ASSERT_TRUE(next.has_value()) << "no new path within 0.5 s of the wall being seen";
  EXPECT_EQ(next->version, 2u);
  EXPECT_NE(log.find("an obstacle blocks the path"), std::string::npos) << log;
  EXPECT_EQ(next->waypoints.back(), goal);
  const front_end::Path2D path = xy(next->waypoints);
  double clearance = 1e9;
  for (std::size_t i = 1; i < path.size(); ++i) {
    EXPECT_TRUE(walled.clearance.segmentFree2D(path[i - 1], path[i])) << "segment " << i;
    const double len = (path[i] - path[i - 1]).norm();
    for (double s = 0.0; s <= len; s += 0.02) {
      clearance = std::min(clearance,
                           walled.obstacles[0].horizontalDistance(path[i - 1] + (path[i] - path[i - 1]) * (s / len)));
    }
  }
  EXPECT_GT(clearance, 0.25) << "the new path keeps clear of the wall";
}

TEST(AgentPlanner, AFrozenGuidanceIsThePathOnceAndForAll) {
  const config::PlannerParams params = deterministic();
  KnownMap walled({-4, -8}, {20, 8}, 0.5, 0.5, {box({6, 0, 2}, {1, 4, 4})});
  const Eigen::Vector3d start(0, 0, 1.5), goal(12, 0, 1.5);
  const front_end::Path2D frozen = {{0, 0}, {6, 5}, {12, 0}};
  Flyer f(params, {2, 2, goal}, start, 11);
  f.planner.freezeGuidance(frozen);
  f.peers = {peerWithPath(1, 1, {Eigen::Vector3d(6, -4, 1.5), Eigen::Vector3d(6, 6, 1.5)}, 1)};  // crosses it
  const PlanningOutput first = f.step(0.0, walled.clearance, true);
  ASSERT_TRUE(first.path.has_value());
  EXPECT_EQ(xy(first.path->waypoints), frozen);
  EXPECT_EQ(first.path->waypoints.back(), goal);
  EXPECT_EQ(count(first, PriorityKind::kReplanRequest), 0) << "the priority rules do not apply to it";
  for (int i = 1; i < 300; ++i) {
    EXPECT_FALSE(f.step(0.01 * i, walled.clearance, i % 10 == 0).path.has_value()) << "t = " << 0.01 * i;
  }
  EXPECT_EQ(f.planner.replans(), 1u);
  EXPECT_GE(f.planner.lastBackEnd().time, 0.0) << "the back end flies it";
}

TEST(AgentPlanner, PlainModeIgnoresThePeersPaths) {
  KnownMap m({-6, -8}, {14, 8}, 0.5, 0.5, {});
  config::PlannerParams params = deterministic();
  params.front_end = "plain";
  const PeerState one = peerWithPath(1, 1, {kCrossStart[0], kCrossGoal[0]}, 1);
  Flyer two(params, {2, 2, kCrossGoal[1]}, kCrossStart[1], 102);
  two.peers = {one};
  const PlanningOutput out = two.step(0.0, m.clearance, true);
  ASSERT_TRUE(out.path.has_value());
  // On an open map the plain search takes the straight line, right across agent 1's path.
  EXPECT_EQ(out.path->waypoints.size(), 2u);
  EXPECT_TRUE(crossesInside(xy(out.path->waypoints), kCrossStart[1].head<2>(), xy(one.path.waypoints), params.r_thr));
  EXPECT_EQ(count(out, PriorityKind::kReplanRequest) + count(out, PriorityKind::kYield), 0);
  EXPECT_EQ(two.planner.detail(), "");
  // And later steps do not treat the crossing as a reason to re-plan.
  for (int i = 1; i <= 20; ++i) {
    const PlanningOutput later = two.step(0.1 * i, m.clearance, false);
    EXPECT_FALSE(later.path.has_value()) << "t = " << 0.1 * i;
    EXPECT_EQ(count(later, PriorityKind::kReplanRequest) + count(later, PriorityKind::kYield), 0);
  }
}

}  // namespace
}  // namespace swarm::planning
