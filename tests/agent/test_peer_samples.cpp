// The lockstep selection of peers' samples (agent/node/peer_samples.hpp): a tick uses exactly the versions its
// clock lists, whatever else has arrived, in the orderings that broke it when the newest sample was used.
#include <gtest/gtest.h>

#include "agent/node/peer_samples.hpp"

namespace swarm::agent {
namespace {

PoseSample pose(double x) { return {x, Eigen::Vector3d(x, 0, 1), Eigen::Vector3d::Zero(), 0.0}; }

planning::SharedTrajectory trajectory(std::uint32_t version, double start) {
  planning::SharedTrajectory t;
  t.version = version;
  t.spline = UniformBSpline(std::vector<Eigen::Vector3d>(6, Eigen::Vector3d(start, 0, 1)), 6, start, 0.5);
  t.stamp = start;
  return t;
}

planning::PriorityMessage message(std::uint32_t version, planning::PriorityKind kind, int level = 2) {
  planning::PriorityMessage m;
  m.from = 2;
  m.version = version;
  m.kind = kind;
  m.level = level;
  return m;
}

ListedVersions listed(std::uint64_t pose, std::uint64_t path = 0, std::uint64_t traj = 0, std::uint64_t prio = 0) {
  ListedVersions l;
  l.pose = pose;
  l.path = path;
  l.trajectory = traj;
  l.priority = prio;
  return l;
}

TEST(PeerSamples, APeerOneTickAheadIsSeenAsListed) {
  PeerSamples p(2, 2);
  p.poses.add(10, pose(0.10));  // answered tick 10 (listed for tick 11)
  p.poses.add(11, pose(0.11));  // already answered tick 11 too
  std::vector<planning::PriorityMessage> m;
  EXPECT_EQ(p.missing(listed(10)), "");
  const planning::PeerState s = p.select(listed(10), m);
  EXPECT_EQ(s.seq, 10u);
  EXPECT_DOUBLE_EQ(s.position.x(), 0.10);
  // The next tick lists 11: the sample that arrived early is still there.
  EXPECT_DOUBLE_EQ(p.select(listed(11), m).position.x(), 0.11);
}

TEST(PeerSamples, OfTwoTrajectoriesTheListedOneIsUsed) {
  PeerSamples p(2, 2);
  p.poses.add(1, pose(0));
  p.trajectories.add(3, trajectory(3, 1.0));
  p.trajectories.add(4, trajectory(4, 1.5));
  std::vector<planning::PriorityMessage> m;
  planning::PeerState s = p.select(listed(1, 0, 3), m);
  EXPECT_EQ(s.trajectory.version, 3u);
  EXPECT_DOUBLE_EQ(s.trajectory.spline.startTime(), 1.0);
  s = p.select(listed(1, 0, 4), m);
  EXPECT_EQ(s.trajectory.version, 4u);
}

TEST(PeerSamples, ALateSampleHoldsTheBarrierAndIsUsedOnceItArrives) {
  PeerSamples p(2, 2);
  p.poses.add(5, pose(0.05));
  p.trajectories.add(1, trajectory(1, 0.0));
  EXPECT_EQ(p.missing(listed(6, 0, 2)), "pose 5/6, trajectory 1/2");
  p.poses.add(6, pose(0.06));
  EXPECT_EQ(p.missing(listed(6, 0, 2)), "trajectory 1/2");
  p.trajectories.add(2, trajectory(2, 0.5));
  EXPECT_EQ(p.missing(listed(6, 0, 2)), "");
  std::vector<planning::PriorityMessage> m;
  const planning::PeerState s = p.select(listed(6, 0, 2), m);
  EXPECT_EQ(s.seq, 6u);
  EXPECT_EQ(s.trajectory.version, 2u);
}

TEST(PeerSamples, NothingListedMeansNothingKnown) {
  PeerSamples p(2, 5);
  p.trajectories.add(1, trajectory(1, 0.0));  // arrived, but the clock does not list it yet
  std::vector<planning::PriorityMessage> m;
  const planning::PeerState s = p.select(listed(0), m);
  EXPECT_LT(s.stamp, 0.0);
  EXPECT_EQ(s.trajectory.version, 0u);
  EXPECT_EQ(s.path.version, 0u);
  EXPECT_EQ(s.priority, 5);  // the scenario's until it announces one
}

TEST(PeerSamples, AMissingListedSampleFallsBackToTheLastValidOne) {
  PeerSamples p(2, 2);
  p.trajectories.add(1, trajectory(1, 0.0));
  p.trajectories.add(2, std::nullopt);        // failed validation (counted by the link)
  EXPECT_EQ(p.missing(listed(0, 0, 2)), "");  // a rejected sample does not stall the barrier
  std::vector<planning::PriorityMessage> m;
  EXPECT_EQ(p.select(listed(0, 0, 2), m).trajectory.version, 1u);
}

TEST(PeerSamples, AFarRejectedVersionNeitherOpensTheBarrierNorShadowsRealSamples) {
  PeerSamples p(2, 2);
  p.trajectories.add(1, trajectory(1, 0.0));
  EXPECT_FALSE(p.trajectories.add(1000000, std::nullopt));  // e.g. a stranger's forged version
  EXPECT_EQ(p.missing(listed(0, 0, 2)), "trajectory 1/2");
  EXPECT_TRUE(p.trajectories.add(2, trajectory(2, 0.5)));
  std::vector<planning::PriorityMessage> m;
  EXPECT_EQ(p.select(listed(0, 0, 2), m).trajectory.version, 2u);
}

TEST(PeerSamples, OldAndDuplicateVersionsAreIgnored) {
  PeerSamples p(2, 2);
  EXPECT_TRUE(p.trajectories.add(3, trajectory(3, 1.0)));
  EXPECT_FALSE(p.trajectories.add(3, trajectory(3, 9.0)));  // a duplicate
  EXPECT_FALSE(p.trajectories.add(2, trajectory(2, 9.0)));  // a transient-local replay of an older one
  std::vector<planning::PriorityMessage> m;
  EXPECT_DOUBLE_EQ(p.select(listed(0, 0, 3), m).trajectory.spline.startTime(), 1.0);
}

TEST(PeerSamples, PriorityMessagesAreHandedOverOnceInOrderUpToTheListedVersion) {
  PeerSamples p(2, 2);
  p.priorities.add(1, message(1, planning::PriorityKind::kHeartbeat));
  p.priorities.add(2, message(2, planning::PriorityKind::kReplanRequest));
  p.priorities.add(3, message(3, planning::PriorityKind::kYield, 1));  // the peer is a tick ahead
  std::vector<planning::PriorityMessage> m;
  p.select(listed(0, 0, 0, 2), m);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].version, 1u);
  EXPECT_EQ(m[1].version, 2u);
  m.clear();
  planning::PeerState s = p.select(listed(0, 0, 0, 2), m);  // the same listing again: nothing new
  EXPECT_TRUE(m.empty());
  EXPECT_EQ(s.priority, 2);
  s = p.select(listed(0, 0, 0, 3), m);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].kind, planning::PriorityKind::kYield);
  EXPECT_EQ(s.priority, 1);  // its announced level
}

TEST(PeerSamples, ASampleTheMiddlewareDroppedIsReported) {
  PeerSamples p(2, 2);
  p.poses.add(5, pose(0.05));
  p.poses.add(7, pose(0.07));           // 6 never arrived
  EXPECT_EQ(p.missing(listed(6)), "");  // later ones did: waiting would never end
  EXPECT_EQ(p.skipped(listed(6)), "pose 6");
  EXPECT_EQ(p.skipped(listed(7)), "");
  std::vector<planning::PriorityMessage> m;
  EXPECT_EQ(p.select(listed(6), m).seq, 5u);
}

TEST(PeerSamples, HistoryStaysBounded) {
  VersionHistory<PoseSample> h;
  for (std::uint64_t v = 1; v <= 1000; ++v) h.add(v, pose(static_cast<double>(v)));
  EXPECT_LE(h.size(), VersionHistory<PoseSample>::kCapacity);
  ASSERT_NE(h.at(1000), nullptr);
  EXPECT_DOUBLE_EQ(h.at(1000)->stamp, 1000.0);
  h.release(1000);
  EXPECT_EQ(h.size(), 1u);
}

TEST(PeerSamples, RealtimeUsesTheNewest) {
  PeerSamples p(2, 2);
  p.poses.add(10, pose(0.10));
  p.poses.add(11, pose(0.11));
  std::vector<planning::PriorityMessage> m;
  EXPECT_EQ(p.selectNewest(true, m).seq, 11u);
}

}  // namespace
}  // namespace swarm::agent
