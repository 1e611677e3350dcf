// The agent's side of the lockstep barrier without DDS (agent/node/tick_barrier.hpp): a tick is handed over
// only once the own ground truth of that tick and every sample the clock lists of a live peer are held, and it
// then sees exactly the listed versions, whatever came later; the world's waiting phase is answered only while
// it is the newest clock; a world started again (--resume) numbers its samples afresh and is still heard.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "agent/node/tick_barrier.hpp"
#include "tests/fuzz/samples.hpp"

namespace swarm::agent {
namespace {

const Scenario& forest() {
  static const Scenario sc = loadScenarioFile(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml");
  return sc;
}

// Tick `tick` of a lockstep clock listing, for agent 2, pose `pose2` and nothing else of any agent.
Clock clockListing(std::uint64_t tick, std::uint64_t pose2, MissionPhase phase = PHASE_RUNNING) {
  Clock c = test::sampleClock(forest(), tick);
  c.phase(phase);
  for (AgentTick& a : c.agents()) {
    a.scan_seq(0);
    a.path_version(0);
    a.trajectory_version(0);
    a.priority_version(0);
    a.pose_seq(a.agent_id() == 2 ? pose2 : 0);
  }
  return c;
}

Pose poseOf(std::uint32_t id, std::uint64_t seq, double x) {
  Pose p = test::samplePose(id, seq);
  p.position().x(x);
  return p;
}

TEST(TickBarrier, ALockstepTickWaitsForTheListedPeerSampleAndSeesExactlyIt) {
  std::vector<std::string> rejected;
  TickBarrier b(1, forest(), [&](const std::string& why) { rejected.push_back(why); });
  TickInput in;
  TickBarrier::Lack lack;
  ASSERT_TRUE(b.clock(clockListing(5, 2)));
  ASSERT_TRUE(b.groundTruth(test::sampleGroundTruth(forest(), 1, 0.05)));
  b.pose(poseOf(2, 1, 10.0));
  EXPECT_EQ(b.next(in, lack), TickBarrier::Result::kWaiting);
  EXPECT_EQ(lack.what, TickBarrier::Lack::What::kPeers);
  EXPECT_NE(lack.why.find("agent 2: pose 1/2"), std::string::npos) << lack.why;
  // Agent 2 is a tick ahead: its poses 2 and 3 are both here before this agent takes tick 5.
  b.pose(poseOf(2, 2, 20.0));
  b.pose(poseOf(2, 3, 30.0));
  ASSERT_EQ(b.next(in, lack), TickBarrier::Result::kTick);
  EXPECT_EQ(in.tick, 5u);
  EXPECT_TRUE(in.running);
  ASSERT_EQ(in.peers.size(), 2u);  // agents 2 and 3, in scenario order
  EXPECT_EQ(in.peers[0].id, 2u);
  EXPECT_DOUBLE_EQ(in.peers[0].position.x(), 20.0) << "the listed pose, not the newest";
  EXPECT_EQ(in.peers[0].seq, 2u);
  EXPECT_TRUE(rejected.empty());
  EXPECT_EQ(b.next(in, lack), TickBarrier::Result::kWaiting);  // handed over once
}

TEST(TickBarrier, ALockstepTickWaitsForTheOwnGroundTruthOfThatTick) {
  TickBarrier b(1, forest(), [](const std::string&) {});
  TickInput in;
  TickBarrier::Lack lack;
  b.clock(clockListing(7, 0));
  b.groundTruth(test::sampleGroundTruth(forest(), 1, 0.06));  // the previous tick's
  EXPECT_EQ(b.next(in, lack), TickBarrier::Result::kWaiting);
  EXPECT_EQ(lack.what, TickBarrier::Lack::What::kGroundTruth);
  b.groundTruth(test::sampleGroundTruth(forest(), 1, 0.07));
  ASSERT_EQ(b.next(in, lack), TickBarrier::Result::kTick);
  EXPECT_DOUBLE_EQ(in.own.stamp, 0.07);
}

TEST(TickBarrier, AWaitingClockIsAnsweredOnlyWhileItIsTheNewest) {
  TickBarrier b(1, forest(), [](const std::string&) {});
  TickInput in;
  TickBarrier::Lack lack;
  b.groundTruth(test::sampleGroundTruth(forest(), 1, 0.0));
  b.clock(clockListing(0, 0, PHASE_WAITING));
  ASSERT_EQ(b.next(in, lack), TickBarrier::Result::kTick);
  EXPECT_FALSE(in.running);
  b.clock(clockListing(0, 0, PHASE_WAITING));
  b.clock(clockListing(0, 0, PHASE_RUNNING));
  ASSERT_EQ(b.next(in, lack), TickBarrier::Result::kTick);
  EXPECT_TRUE(in.running) << "the waiting repeat under the running tick is skipped";
  b.clock(clockListing(1, 0, PHASE_ENDED));
  EXPECT_EQ(b.next(in, lack), TickBarrier::Result::kEnded);
}

// A world killed and started with --resume writes its ground truth numbered from 1 again.
TEST(TickBarrier, AResumedWorldsRenumberedGroundTruthIsHeard) {
  TickBarrier b(1, forest(), [](const std::string&) {});
  TickInput in;
  TickBarrier::Lack lack;
  GroundTruth g = test::sampleGroundTruth(forest(), 1, 6.0);
  g.header().seq(601);
  b.groundTruth(g);
  b.clock(clockListing(600, 0));
  ASSERT_EQ(b.next(in, lack), TickBarrier::Result::kTick);
  GroundTruth again = test::sampleGroundTruth(forest(), 1, 6.01);
  again.header().seq(1);  // the new world's first
  EXPECT_TRUE(b.groundTruth(again));
  EXPECT_FALSE(b.groundTruth(again)) << "a repeat of the last one is ignored";
  b.clock(clockListing(601, 0));
  ASSERT_EQ(b.next(in, lack), TickBarrier::Result::kTick);
  EXPECT_DOUBLE_EQ(in.own.stamp, 6.01);
}

TEST(TickBarrier, SamplesThatFailTheirChecksAreRejectedAndNeverHandedOver) {
  std::vector<std::string> rejected;
  TickBarrier b(1, forest(), [&](const std::string& why) { rejected.push_back(why); });
  GroundTruth bad = test::sampleGroundTruth(forest(), 1, 0.05);
  bad.position().x(std::nan(""));
  EXPECT_FALSE(b.groundTruth(bad));
  EXPECT_FALSE(b.pose(poseOf(9, 1, 0.0)));  // not in the scenario
  EXPECT_FALSE(b.pose(poseOf(1, 1, 0.0)));  // our own, echoed: ignored, not rejected
  ASSERT_EQ(rejected.size(), 2u);
  EXPECT_NE(rejected[0].find("non-finite"), std::string::npos) << rejected[0];
  EXPECT_NE(rejected[1].find("agent 9, which is not in the scenario"), std::string::npos) << rejected[1];
  TickInput in;
  TickBarrier::Lack lack;
  b.clock(clockListing(5, 0));
  EXPECT_EQ(b.next(in, lack), TickBarrier::Result::kWaiting);
  EXPECT_EQ(lack.what, TickBarrier::Lack::What::kGroundTruth);
}

}  // namespace
}  // namespace swarm::agent
