// The world's mission rules, driven in-process through WorldCore with hand-made samples: who has joined, an
// agent that answered but whose participant is gone, a silent agent lost, a non-finite command flown as a
// failsafe, a restarted process handed its landed vehicle back, the status an answer announced holding the
// end back, the timeout, a collision, and a mission resumed from the files a killed world left.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "simulator/core/mission_files.hpp"
#include "simulator/core/world_core.hpp"

namespace swarm::sim {
namespace {

Scenario scenario(int agents) {
  Scenario sc;
  sc.name = "core";
  sc.bounds.min = Eigen::Vector3d(-20, -20, 0);
  sc.bounds.max = Eigen::Vector3d(20, 20, 6);
  for (int i = 0; i < agents; ++i) {
    AgentSpec a;
    a.id = static_cast<std::uint32_t>(i + 1);
    a.start = Eigen::Vector3d(0, 4.0 * i, 1.2);
    a.goal = Eigen::Vector3d(10, 4.0 * i, 1.2);
    sc.agents.push_back(a);
  }
  sc.mission.timeout_s = 60.0;
  return sc;
}

ProcessId process(std::uint32_t id, std::uint8_t generation = 0) {
  ProcessId p{};
  p[0] = static_cast<std::uint8_t>(id);
  p[1] = generation;
  return p;
}

// A command answering `tick` (at dt = 0.01 s), with rotors at `w`.
ControlCommand answer(std::uint32_t id, std::uint64_t tick, std::uint64_t seq, double w = 0.0,
                      std::uint32_t status_version = 0) {
  ControlCommand c;
  c.agent_id(id);
  c.kind(COMMAND_ROTOR_SPEEDS);
  c.tick(tick);
  c.header().seq(seq);
  c.header().stamp(0.01 * static_cast<double>(tick));
  c.rotor_speed({w, w, w, w});
  c.armed(w > 0.0);
  c.status_version(status_version);
  return c;
}

CommandIn from(ControlCommand c, std::uint8_t generation = 0, bool writer_gone = false) {
  const std::uint32_t id = c.agent_id();
  return {std::move(c), generation + 1u, process(id, generation), writer_gone};
}

Status status(std::uint32_t id, std::uint32_t version, bool at_goal) {
  Status s;
  s.agent_id(id);
  s.version(version);
  s.goal_reached(at_goal);
  s.state(at_goal ? AGENT_GOAL_REACHED : AGENT_FLYING);
  return s;
}

// Every agent of `core` answers its current tick (seq = tick + 1).
void answerAll(WorldCore& core, double w = 0.0) {
  for (const AgentSpec& a : core.scenario().agents) core.command(from(answer(a.id, core.tick(), core.tick() + 1, w)));
}

const AgentListing& listed(const WorldCore& core, std::uint32_t id) {
  static std::vector<AgentListing> l;
  l = core.listing();
  for (const AgentListing& a : l) {
    if (a.id == id) return a;
  }
  throw std::logic_error("no agent " + std::to_string(id));
}

bool hasEvent(const nlohmann::json& report, const std::string& kind, std::uint32_t agent) {
  for (const nlohmann::json& e : report["events"]) {
    if (e["kind"] == kind && e.value("agent", 0u) == agent) return true;
  }
  return false;
}

TEST(WorldCore, AnAgentJoinsByAnsweringTheFirstTickAndOnlyThat) {
  const Scenario sc = scenario(2);
  WorldCore core(sc, {});
  EXPECT_EQ(core.notJoined(), (std::vector<std::uint32_t>{1, 2}));
  core.command(from(answer(1, 0, 1)));
  EXPECT_EQ(core.notJoined(), (std::vector<std::uint32_t>{2}));
  core.command(from(answer(2, 7, 1)));  // a tick that has not happened: refused
  EXPECT_FALSE(core.allJoined());
  core.command(from(answer(2, 0, 2)));
  EXPECT_TRUE(core.allJoined());
  EXPECT_EQ(core.report({})["rejected_commands"]["by_reason"]["answers a tick that has not happened"], 1);
}

TEST(WorldCore, AnAgentThatAnsweredButWhoseParticipantIsGoneMustAnswerAgain) {
  const Scenario sc = scenario(2);
  WorldCore core(sc, {});
  answerAll(core);
  ASSERT_TRUE(core.allJoined());
  EXPECT_TRUE(core.participantGone(2));
  EXPECT_EQ(core.notJoined(), (std::vector<std::uint32_t>{2}));
  EXPECT_FALSE(core.participantGone(2));  // nothing left to undo
  core.command(from(answer(2, 0, 2)));    // over a connection that works
  EXPECT_TRUE(core.allJoined());
}

TEST(WorldCore, AnAgentSilentAtALockstepTickIsLostAndItsVehicleFliesTheFailsafe) {
  const Scenario sc = scenario(2);
  WorldCore core(sc, {});
  answerAll(core);
  ASSERT_FALSE(core.step().end);
  core.command(from(answer(1, core.tick(), 5)));
  EXPECT_EQ(core.missing().commands, 1u);
  EXPECT_TRUE(listed(core, 2).live);
  EXPECT_EQ(core.answersOverdue(), (std::vector<std::uint32_t>{2}));
  EXPECT_TRUE(core.missing().none());  // the lost agent is not waited for
  EXPECT_FALSE(listed(core, 2).live);
  EXPECT_TRUE(listed(core, 1).live);
  ASSERT_FALSE(core.step().end);
  EXPECT_EQ(core.state(1).mode, VehicleMode::kLost);
  EXPECT_EQ(core.report({})["lost_agents"], nlohmann::json::array({2}));
}

TEST(WorldCore, ALockstepTickWaitsForTheStatusItsAnswerAnnouncedFromTheProcessThatSpeaksForTheId) {
  const Scenario sc = scenario(1);
  WorldCore core(sc, {});
  answerAll(core);
  ASSERT_FALSE(core.step().end);
  core.command(from(answer(1, core.tick(), 5, 0.0, 1)));
  EXPECT_EQ(core.missing().statuses, 1u);
  core.status({status(1, 1, false), process(1, 9)});  // another participant's
  EXPECT_EQ(core.missing().statuses, 1u);
  core.status({status(1, 1, false), process(1)});
  EXPECT_TRUE(core.missing().none());
}

// An agent's status names the peers it counts out, and those off their trajectories: each newly named one is
// an event (the evidence that the agent noticed), once; a list that names the agent itself or an unknown id,
// or is out of order, is refused.
TEST(WorldCore, APeerAnAgentNewlyCountsOutIsAnEventOnceAndAForgedListIsRefused) {
  const Scenario sc = scenario(3);
  WorldCore core(sc, {});
  answerAll(core);
  ASSERT_FALSE(core.step().end);
  const auto announce = [&](std::uint32_t version, std::vector<std::uint32_t> down,
                            std::vector<std::uint32_t> off = {}) {
    Status st = status(2, version, false);
    st.peers_down(std::move(down));
    st.peers_off_trajectory(std::move(off));
    core.status({st, process(2)});
    for (const AgentSpec& a : sc.agents) {
      core.command(from(answer(a.id, core.tick(), core.tick() + 1, 0.0, a.id == 2 ? version : 0)));
    }
    ASSERT_FALSE(core.step().end);
  };
  const auto seen = [&](const char* kind = "peer_down_seen") {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
    const nlohmann::json report = core.report({});
    for (const nlohmann::json& e : report["events"]) {
      if (e["kind"] == kind) out.emplace_back(e["agent"], e["peer"]);
    }
    return out;
  };
  announce(1, {2});  // itself
  announce(2, {7});  // no such agent
  announce(3, {3, 1});
  EXPECT_TRUE(seen().empty());
  announce(4, {1});
  announce(5, {1, 3});
  announce(6, {1, 3});
  announce(7, {});
  announce(8, {3});  // counted out again after it came back
  EXPECT_EQ(seen(), (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{2, 1}, {2, 3}, {2, 3}}));
  EXPECT_EQ(seen("peer_down_cleared"), (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{2, 1}, {2, 3}}));
  announce(9, {3}, {4});  // no such agent
  announce(10, {3}, {1});
  EXPECT_EQ(seen("peer_off_trajectory_seen"), (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{2, 1}}));
}

// Each change of an agent's state in its statuses is an agent_state event, with the status's reason; a status
// with a state the IDL does not define, or a detail that is not printable text, is ignored whole.
TEST(WorldCore, AnAgentsStateChangesAreEventsAndAForgedStateOrDetailIsRefused) {
  const Scenario sc = scenario(2);
  WorldCore core(sc, {});
  answerAll(core);
  ASSERT_FALSE(core.step().end);
  const auto say = [&](std::uint32_t version, AgentState state, const std::string& detail) {
    Status st = status(2, version, false);
    st.state(state);
    st.detail(detail);
    core.status({st, process(2)});
    for (const AgentSpec& a : sc.agents) {
      core.command(from(answer(a.id, core.tick(), core.tick() + 1, 0.0, a.id == 2 ? version : 0)));
    }
    ASSERT_FALSE(core.step().end);
  };
  const auto states = [&] {
    std::vector<std::pair<std::string, std::string>> out;
    const nlohmann::json report = core.report({});
    for (const nlohmann::json& e : report["events"]) {
      if (e["kind"] == "agent_state" && e["agent"] == 2) out.emplace_back(e["state"], e["detail"]);
    }
    return out;
  };
  say(1, AGENT_TAKING_OFF, "climbing");
  say(2, AGENT_TAKING_OFF, "still climbing");  // the same state: no event
  say(3, static_cast<AgentState>(42), "forged");
  say(4, AGENT_FLYING,
      "bad\x01"
      "byte");
  say(5, AGENT_FLYING, "following the trajectory");
  EXPECT_EQ(states(), (std::vector<std::pair<std::string, std::string>>{{"taking_off", "climbing"},
                                                                        {"flying", "following the trajectory"}}));
}

TEST(WorldCore, ANonFiniteCommandFromTheAgentIsAFaultButNotFromAWriterThatIsGone) {
  const Scenario sc = scenario(2);
  WorldCore core(sc, {});
  answerAll(core);
  ASSERT_FALSE(core.step().end);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  core.command(from(answer(1, core.tick(), 5, nan), 0, true));  // its participant is gone: only refused
  EXPECT_TRUE(listed(core, 1).live);
  core.command(from(answer(2, core.tick(), 5, nan)));
  EXPECT_FALSE(listed(core, 2).live);
  ASSERT_FALSE(core.step().end);
  EXPECT_EQ(core.state(1).mode, VehicleMode::kLost);
  EXPECT_NE(core.state(0).mode, VehicleMode::kLost);
  const nlohmann::json report = core.report({});
  EXPECT_EQ(report["lost_agents"], nlohmann::json::array({2}));
  EXPECT_EQ(report["rejected_commands"]["by_reason"]["non-finite rotor speed (a fault: the vehicle went to failsafe)"],
            1);
}

TEST(WorldCore, ARestartedProcessNumbersAfreshAndIsHandedItsVehicleOnceTheFailsafeLandedIt) {
  const Scenario sc = scenario(2);  // agent 2 flies on, so that the mission does
  WorldCore core(sc, {});
  answerAll(core);
  ASSERT_FALSE(core.step().end);
  std::uint64_t seq2 = 10;
  core.command(from(answer(1, core.tick(), 100)));
  core.command(from(answer(2, core.tick(), ++seq2)));
  ASSERT_FALSE(core.step().end);
  core.command(from(answer(2, core.tick(), ++seq2)));
  EXPECT_EQ(core.answersOverdue(), (std::vector<std::uint32_t>{1}));  // its process died
  ASSERT_FALSE(core.step().end);
  // A new process (a second owner of the id) starts its numbering at 1.
  core.command(from(answer(1, core.tick(), 1), 1));
  core.command(from(answer(2, core.tick(), ++seq2)));
  EXPECT_EQ(core.restartedAgents(), (std::vector<std::uint32_t>{1}));
  EXPECT_TRUE(hasEvent(core.report({}), "restarted", 1));
  EXPECT_FALSE(listed(core, 1).live);
  bool handed_back = false;
  for (std::uint64_t seq = 2; seq < 1000 && !handed_back; ++seq) {
    ASSERT_FALSE(core.step().end);
    core.command(from(answer(1, core.tick(), seq), 1));
    core.command(from(answer(2, core.tick(), ++seq2)));
    handed_back = listed(core, 1).live;
  }
  ASSERT_TRUE(handed_back) << "the landed vehicle was never handed back";
  EXPECT_EQ(core.state(0).mode, VehicleMode::kLanded);
  EXPECT_TRUE(hasEvent(core.report({}), "handed_back", 1));
  EXPECT_EQ(core.report({})["rejected_commands"]["total"], 0);
}

TEST(WorldCore, TheMissionEndsAtItsGoalOnlyOnceTheStatusTheAnswerAnnouncedSaysSo) {
  Scenario sc = scenario(1);
  sc.agents[0].start.z() = 0.3;
  sc.agents[0].goal = sc.agents[0].start;  // the landed vehicle is at its goal by ground truth
  WorldCore core(sc, {});
  core.status({status(1, 1, true), process(1)});  // not announced yet
  answerAll(core);
  ASSERT_FALSE(core.step().end);
  ASSERT_TRUE(core.recorder().reached(1));
  core.command(from(answer(1, core.tick(), 5)));
  EXPECT_FALSE(core.step().end) << "ended on a status no answer announced";
  core.command(from(answer(1, core.tick(), 6, 0.0, 1)));
  const auto end = core.step().end;
  ASSERT_TRUE(end);
  EXPECT_EQ(end->reason, "every vehicle reached its goal");
  EXPECT_FALSE(end->timed_out);
}

TEST(WorldCore, TheMissionEndsAtItsTimeout) {
  const Scenario sc = scenario(1);
  WorldCore core(sc, {true, 0.05});
  std::optional<WorldCore::End> end;
  int steps = 0;
  while (!end && steps < 100) {
    answerAll(core);
    end = core.step().end;
    ++steps;
  }
  ASSERT_TRUE(end);
  EXPECT_EQ(steps, 5);
  EXPECT_EQ(end->reason, "timeout");
  EXPECT_TRUE(end->timed_out);
}

TEST(WorldCore, AVehicleThatHitsAnObstacleIsCrashedOutOfTheMissionAndTheEventRecorded) {
  Scenario sc = scenario(1);
  Obstacle roof;
  roof.shape = Obstacle::Shape::kBox;
  roof.center = Eigen::Vector3d(0, 0, 2.0);
  roof.size = Eigen::Vector3d(2, 2, 0.4);
  sc.obstacles.push_back(roof);
  WorldCore core(sc, {});
  std::vector<ContactEpisode> hits;
  for (int k = 0; k < 300 && hits.empty(); ++k) {
    answerAll(core, sc.vehicle.rotor_speed_max);
    hits = core.step().collisions;
  }
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_EQ(hits[0].kind, ContactEpisode::Kind::kObstacle);
  EXPECT_EQ(core.state(0).mode, VehicleMode::kCrashed);
  EXPECT_FALSE(listed(core, 1).live);
  const nlohmann::json report = core.report({});
  EXPECT_EQ(report["collisions"]["obstacle"], 1);
  EXPECT_TRUE(hasEvent(report, "obstacle", 1));
}

TEST(WorldCore, AResumedMissionGoesOnFromItsLastLoggedTickWithItsEventsAndJoinsThere) {
  const Scenario sc = scenario(2);
  const std::string dir = ::testing::TempDir() + "/world_core_resume";
  std::filesystem::remove_all(dir);
  std::vector<VehicleState> last;
  {
    MissionFiles files(dir);
    WorldCore core(sc, {}, &files);
    answerAll(core);
    for (int k = 0; k < 30; ++k) {
      ASSERT_FALSE(core.step().end);
      if (k == 10) core.command(from(answer(2, core.tick(), 1), 1));  // agent 2 restarted
      answerAll(core, sc.vehicle.hoverRotorSpeed() * 1.05);
    }
    for (std::size_t i = 0; i < core.vehicleCount(); ++i) last.push_back(core.state(i));
  }
  std::ofstream(MissionFiles::groundTruthPath(dir), std::ios::app) << "0.31,1,0,0";  // a tick cut short
  const ResumePoint point = readResumePoint(MissionFiles::groundTruthPath(dir), MissionFiles::eventsPath(dir), sc);
  MissionFiles files(dir, &point);
  WorldCore core(sc, {}, &files, &point);
  EXPECT_EQ(core.tick(), 30u);
  EXPECT_EQ(core.startTick(), 30u);
  EXPECT_NEAR((core.state(1).position - last[1].position).norm(), 0.0, 1e-12);
  EXPECT_EQ(core.restartedAgents(), (std::vector<std::uint32_t>{2}));
  core.command(from(answer(1, 0, 1)));  // an answer to the old first tick does not join
  EXPECT_EQ(core.notJoined(), (std::vector<std::uint32_t>{1, 2}));
  answerAll(core);
  EXPECT_TRUE(core.allJoined());
  ASSERT_FALSE(core.step().end);
  EXPECT_TRUE(hasEvent(core.report({}), "restarted", 2));
  const GroundTruthLog log = readGroundTruthLog(MissionFiles::groundTruthPath(dir), sc);
  EXPECT_EQ(log.ticks.size(), 31u);  // the cut tick is gone, the resumed one appended
  std::ifstream events(MissionFiles::eventsPath(dir));
  std::string text((std::istreambuf_iterator<char>(events)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("world_resumed"), std::string::npos);
  // And once more: a world resumed twice reads its own resume event back.
  EXPECT_NO_THROW(readResumePoint(MissionFiles::groundTruthPath(dir), MissionFiles::eventsPath(dir), sc));
}

}  // namespace
}  // namespace swarm::sim
