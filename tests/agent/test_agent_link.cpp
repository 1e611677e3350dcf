// AgentLink (agent/node/agent_link.hpp), the agent's DDS boundary, in this process against a world and a peer
// that the test plays with participants of its own on a private domain (loopback).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include "agent/node/agent_link.hpp"
#include "common/dds/convert.hpp"
#include "common/dds/participant.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/topics.hpp"
#include "common/dds/writer.hpp"
#include "common/scenario/scenario.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;

// A realtime world: the own ground truth of agent 1 and a clock that lists every agent live (running: with the
// pose versions `pose_of(id)`), or, while it waits for agents to join, repeats tick 0 listing agent `id` live
// as `live_of(id)` says.
class FakeWorld {
 public:
  FakeWorld(const dds::DdsOptions& options, const Scenario& sc)
      : sc_(sc), participant_(options, "swarm-world"), clock_(participant_), ground_truth_(participant_, 1) {}

  template <class PoseOf>
  void tick(PoseOf pose_of) {
    ++tick_;
    publish(tick_, PHASE_RUNNING, [&](std::uint32_t id) { return std::pair<bool, std::uint64_t>{true, pose_of(id)}; });
  }
  template <class LiveOf>
  void waiting(LiveOf live_of) {
    publish(0, PHASE_WAITING, [&](std::uint32_t id) { return std::pair<bool, std::uint64_t>{live_of(id), 0}; });
  }

 private:
  // `listed(id)`: whether agent `id` is live, and its pose version.
  template <class Listed>
  void publish(std::uint64_t tick, MissionPhase phase, Listed listed) {
    ++seq_;
    const double t = 0.02 * static_cast<double>(tick);
    GroundTruth g;
    g.agent_id(1);
    g.header().stamp(t);
    g.header().seq(seq_);
    g.position(dds::toIdl(sc_.agents[0].start));
    g.orientation(dds::toIdl(Eigen::Quaterniond::Identity()));
    g.state(VEHICLE_LANDED);
    g.command_stamp(0.0);
    ground_truth_.write(g);
    Clock c;
    c.header().stamp(t);
    c.header().seq(seq_);
    c.tick(tick);
    c.dt(0.02);
    c.mode(CLOCK_MODE_REALTIME);
    c.realtime_factor(1.0);
    c.phase(phase);
    for (const AgentSpec& a : sc_.agents) {
      AgentTick at;
      at.agent_id(a.id);
      const auto [live, pose] = listed(a.id);
      at.live(live);
      at.pose_seq(pose);
      c.agents().push_back(at);
    }
    clock_.write(c);
  }

 private:
  const Scenario& sc_;
  dds::Participant participant_;
  dds::Writer<Clock> clock_;
  dds::Writer<GroundTruth> ground_truth_;
  std::uint64_t tick_ = 0;
  std::uint64_t seq_ = 0;  // of the clock and the ground truth
};

// Agent 1's link of open_3 on a private domain, and the world.
class AgentLinkTest : public ::testing::Test {
 protected:
  static dds::DdsOptions optionsFor(const Scenario& sc) {
    dds::DdsOptions o;
    o.resolve(test::claimDomain(), "localhost", "");
    return o.forAgents(sc.agentIds());
  }
  const Scenario sc = loadScenarioFile(test::dataPath("scenarios/open_3.yaml"));
  const dds::DdsOptions options = optionsFor(sc);
  agent::AgentLink link{options, 1, sc};
  FakeWorld world{options, sc};
};

// A peer whose participant no longer talks to this one (it dropped this one, which did not drop it; with DDS
// Security they never authenticate again) goes unheard while the world lists its poses and its clocks come.
// After twice the world rule's window (20 s: the peer, if it is the one that went dead, makes its own
// participant anew within one) the link makes its participant anew, and only once; a peer that is not on
// the domain at all (agent 3 here) is not a reason.
TEST_F(AgentLinkTest, APeerOnTheDomainThatTheWorldListsButWhoseSamplesNeverComeMakesTheParticipantAnew) {
  dds::Participant silent_peer(options, "swarm-agent-2");  // on the domain, never writes

  std::uint64_t pose = 0;
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t handed = 0, reconnects_by_16s = 0;
  while (std::chrono::steady_clock::now() - start < 30s) {
    world.tick([&](std::uint32_t id) { return id == 1 ? 0 : ++pose; });
    agent::TickInput in;
    if (link.waitTick(1000ms, in) == agent::TickStatus::kTick) ++handed;
    std::this_thread::sleep_for(20ms);
    if (std::chrono::steady_clock::now() - start < 16s) reconnects_by_16s = link.reconnects();
  }
  EXPECT_GT(handed, 100u) << "the link handed over too few ticks for the test to mean anything";
  EXPECT_EQ(reconnects_by_16s, 0u);
  EXPECT_EQ(link.reconnects(), 1u) << "not made anew after 20 s, or made anew again within the doubled window";
}

// The world stops sending to this participant (as a world that dropped it does) while its clock reader stays
// matched: after the world rule's window (10 s) the link makes its participant anew, once, and writes the old
// one's last pose again with its sequence number, so that a peer that never had it (one that comes only now)
// gets the version the world lists. Then the world speaks again and the new participant hands ticks on.
TEST_F(AgentLinkTest, AWorldThatStopsSendingMakesTheParticipantAnewOnceAndTheLastSamplesAreWrittenAgain) {
  const auto pose_of = [](std::uint32_t) { return 0; };
  agent::TickInput in;
  for (int i = 0; i < 50; ++i) {  // the link is up: it hears the world's clock
    world.tick(pose_of);
    link.waitTick(1000ms, in);
  }
  agent::OwnState own;
  own.position = sc.agents[0].start;
  own.orientation = Eigen::Quaterniond::Identity();
  link.publishPose(1.0, own, 0.0);
  const auto silent = std::chrono::steady_clock::now();
  std::uint64_t reconnects_by_8s = 0;
  while (link.reconnects() == 0 && std::chrono::steady_clock::now() - silent < 20s) {
    link.waitTick(1000ms, in);
    if (std::chrono::steady_clock::now() - silent < 8s) reconnects_by_8s = link.reconnects();
  }
  EXPECT_EQ(reconnects_by_8s, 0u);
  ASSERT_EQ(link.reconnects(), 1u) << "a world that sends nothing to a matched reader for 10 s was not noticed";

  dds::Participant late_peer(options.as(dds::agentIdentity(2)), "swarm-agent-2");
  Wakeup wakeup;
  dds::ReaderOptions ro;
  ro.wakeup = &wakeup;
  dds::Reader<Pose> poses(late_peer, ro);
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t handed = 0;
  while (std::chrono::steady_clock::now() - start < 12s) {  // longer than the window: no second reconnect
    world.tick(pose_of);
    if (link.waitTick(1000ms, in) == agent::TickStatus::kTick) ++handed;
    std::this_thread::sleep_for(20ms);
  }
  const auto got = poses.latest(1);
  ASSERT_TRUE(got.has_value()) << "the new participant did not write the old one's last pose again";
  EXPECT_EQ(got->header().seq(), 1u);
  EXPECT_GT(handed, 100u);
  EXPECT_EQ(link.reconnects(), 1u);
}

// A peer that is behind but sends (its poses come, if late) is heard: no new participant.
TEST_F(AgentLinkTest, APeerWhosePosesComeKeepsTheParticipant) {
  dds::Participant peer(options.as(dds::agentIdentity(2)), "swarm-agent-2");
  dds::Writer<Pose> poses(peer, 2);
  std::uint64_t listed = 0;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < 12s) {
    ++listed;
    world.tick([&](std::uint32_t id) { return id == 2 ? listed : 0; });
    if (listed % 25 == 0) {  // the world always lists a newer pose than the last that came
      Pose p;
      p.agent_id(2);
      p.header().seq(listed - 10);
      p.header().stamp(0.02 * static_cast<double>(listed));
      p.orientation(dds::toIdl(Eigen::Quaterniond::Identity()));
      poses.write(p);
    }
    agent::TickInput in;
    link.waitTick(1000ms, in);
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_EQ(link.reconnects(), 0u);
}

// The agent joins (answers the waiting phase) only once every peer the world lists live is matched with it both
// ways on all four peer topics: a peer that writes but does not read yet, or reads one topic less, holds it
// back; a peer the world does not list live (agent 3) does not. (Without this a pair of agents whose DDS
// Security handshake was slow on a loaded host joined unmatched, each waited for the other's first pose, and
// the world declared both lost.)
TEST_F(AgentLinkTest, TheWaitingPhaseIsAnsweredOnlyOnceEveryLivePeerIsMatchedBothWays) {
  const auto live_of = [](std::uint32_t id) { return id != 3; };
  // Waits `seconds` of waiting-phase ticks (one every 200 ms, as the world repeats them) for the link to hand one.
  const auto joins = [&](double seconds) {
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(seconds)) {
      world.waiting(live_of);
      agent::TickInput in;
      if (link.waitTick(200ms, in) == agent::TickStatus::kTick) {
        EXPECT_FALSE(in.running);
        return true;
      }
    }
    return false;
  };
  const dds::DdsOptions peer_options = options.as(dds::agentIdentity(2));
  dds::Participant peer(peer_options, "swarm-agent-2");
  dds::Writer<Pose> poses(peer, 2);
  dds::Writer<Path> paths(peer, 2);
  dds::Writer<Trajectory> trajectories(peer, 2);
  EXPECT_FALSE(joins(3.0)) << "joined while the peer had no swarm/priority writer and no reader";
  dds::Writer<Priority> priorities(peer, 2);
  EXPECT_FALSE(joins(3.0)) << "joined while the peer read none of this agent's samples";
  dds::Reader<Pose> pose_reader(peer);
  dds::Reader<Path> path_reader(peer);
  dds::Reader<Trajectory> trajectory_reader(peer);
  EXPECT_FALSE(joins(3.0)) << "joined while the peer did not read this agent's swarm/priority";
  dds::Reader<Priority> priority_reader(peer);
  EXPECT_TRUE(joins(10.0)) << "did not join once the peer was matched both ways on every peer topic";
}

}  // namespace
}  // namespace swarm
