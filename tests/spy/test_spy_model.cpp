// swarm-spy's logic without a swarm (spy/spy_model.hpp, spy/idl_json.hpp): roles, tables, rate and
// bandwidth statistics, sample summaries, field paths, YAML, and every topic type as JSON.
#include <gtest/gtest.h>

#include <cmath>

#include "spy/idl_json.hpp"
#include "spy/spy_model.hpp"

namespace swarm::spy {
namespace {

TEST(SpyModel, RolesComeFromTheParticipantNames) {
  EXPECT_EQ(roleOf("swarm-world"), "world");
  EXPECT_EQ(roleOf("swarm-agent-12"), "agent 12");
  EXPECT_EQ(roleOf("swarm-launch"), "launcher");
  EXPECT_EQ(roleOf("swarm-spy"), "spy");
  EXPECT_EQ(roleOf("swarm-view"), "view");
  EXPECT_EQ(roleOf("swarm-agent-"), "unknown");
  EXPECT_EQ(roleOf("swarm-agent-x"), "unknown");
  EXPECT_EQ(roleOf("crossing-spy"), "unknown");
}

TEST(SpyModel, TheParticipantsTableListsWorldAgentsLauncherInOrderWithLiveness) {
  std::vector<ParticipantInfo> ps = {{"g3", "swarm-agent-10", "h", 13, 5.0, Liveness::kLost, {10}},
                                     {"g1", "swarm-launch", "h", 11, 5.0, Liveness::kAlive, {}},
                                     {"g2", "swarm-agent-2", "h", 12, 5.0, Liveness::kAlive, {2}},
                                     {"g0", "swarm-world", "h", 10, 5.0, Liveness::kLeft, {}},
                                     {"g4", "other", "", -1, 2.0, Liveness::kAlive, {}}};
  const std::string t = participantsTable(ps);
  const auto at = [&](const std::string& s) { return t.find(s); };
  EXPECT_LT(at("swarm-world"), at("swarm-agent-2"));
  EXPECT_LT(at("swarm-agent-2"), at("swarm-agent-10"));  // by id, not by name
  EXPECT_LT(at("swarm-agent-10"), at("swarm-launch"));
  EXPECT_LT(at("swarm-launch"), at("other"));
  EXPECT_NE(t.find("lost"), std::string::npos);
  EXPECT_NE(t.find("left"), std::string::npos);
  EXPECT_NE(t.find("5 s"), std::string::npos);  // the lease is named
  EXPECT_EQ(t.find("warning"), std::string::npos) << t;  // every agent speaks for its own id alone
}

TEST(SpyModel, TheParticipantsTableWarnsOfTwoLiveProcessesSpeakingForOneId) {
  const std::vector<ParticipantInfo> ps = {{"g2", "swarm-agent-2", "h", 12, 5.0, Liveness::kAlive, {2}},
                                           {"g5", "swarm-agent-2", "h", 15, 5.0, Liveness::kAlive, {2}},
                                           {"g6", "rogue", "h", 16, 5.0, Liveness::kAlive, {3}},
                                           {"g3", "swarm-agent-3", "h", 13, 5.0, Liveness::kLost, {3}}};
  const std::string t = participantsTable(ps);
  EXPECT_NE(t.find("warning: agent 2 is spoken for by 2 live participants: g2 ('swarm-agent-2'), g5 ('swarm-agent-2')"),
            std::string::npos)
      << t;
  EXPECT_EQ(t.find("agent 3 is spoken for"), std::string::npos) << t;  // the other one is lost (a restart)
  EXPECT_NE(t.find("warning: participant g6 ('rogue') speaks for agent 3, which its name does not claim"),
            std::string::npos)
      << t;
}

TEST(SpyModel, TopicsCountWritersAndReadersAndCarryTheirRates) {
  std::vector<EndpointInfo> e(4);
  e[0].topic = e[1].topic = e[2].topic = "swarm/pose";
  e[0].type = "swarm::Pose";
  e[2].writer = false;
  e[3].topic = "swarm/clock";
  const auto topics = summarizeTopics(e, {{"swarm/pose", 300.0}});
  ASSERT_EQ(topics.size(), 2u);
  EXPECT_EQ(topics[1].topic, "swarm/pose");
  EXPECT_EQ(topics[1].type, "swarm::Pose");
  EXPECT_EQ(topics[1].writers, 2);
  EXPECT_EQ(topics[1].readers, 1);
  ASSERT_TRUE(topics[1].rate_hz);
  EXPECT_DOUBLE_EQ(*topics[1].rate_hz, 300.0);
  EXPECT_FALSE(topics[0].rate_hz);
  EXPECT_NE(topicsTable(topics).find("300.0"), std::string::npos);
}

TEST(SpyModel, InfoShowsEveryEndpointsQos) {
  EndpointInfo w;
  w.topic = "swarm/pose";
  w.type = "swarm::Pose";
  w.participant = "swarm-agent-1";
  w.reliability = "reliable";
  w.durability = "volatile";
  w.history = "keep last 4";
  w.deadline = "infinite";
  w.liveliness = "automatic, lease 2 s";
  w.guid = "01.02";
  w.locators = {"UDPv4:[127.0.0.1]:7413"};
  const std::string t = infoText("swarm/pose", {w}, true);
  for (const char* s : {"writers: 1", "writer of swarm-agent-1", "reliable", "volatile", "keep last 4", "infinite",
                        "lease 2 s", "(default)", "01.02", "127.0.0.1"}) {
    EXPECT_NE(t.find(s), std::string::npos) << s << " in\n" << t;
  }
  EXPECT_EQ(infoText("swarm/pose", {w}, false).find("01.02"), std::string::npos);
}

TEST(SpyModel, RatesIntervalsAndBandwidthPerAgentAndInTotal) {
  RateMeter m;
  for (int i = 0; i <= 100; ++i) m.add(1, 0.01 * i, 100);  // 100 Hz, 100 B
  for (int i = 0; i <= 10; ++i) m.add(2, 0.1 * i, 1000);   // 10 Hz, 1 kB
  const auto per = m.perKey();
  EXPECT_NEAR(per.at(1).rate_hz, 100.0, 1e-9);
  EXPECT_NEAR(per.at(1).min_s, 0.01, 1e-12);
  EXPECT_NEAR(per.at(1).max_s, 0.01, 1e-12);
  EXPECT_NEAR(per.at(1).std_s, 0.0, 1e-9);
  EXPECT_NEAR(per.at(1).bytes_per_s, 100.0 * 100, 1e-6);
  EXPECT_NEAR(per.at(2).rate_hz, 10.0, 1e-9);
  EXPECT_NEAR(per.at(2).mean_bytes, 1000.0, 1e-12);
  EXPECT_EQ(m.total().count, 112u);
  EXPECT_NEAR(m.total().rate_hz, 110.0, 1e-9);
  EXPECT_NEAR(m.total().bytes_per_s, 100.0 * 100 + 10.0 * 1000, 1e-6);
  EXPECT_NE(hzTable(m).find("total"), std::string::npos);
  EXPECT_NE(bwTable(m).find("10000"), std::string::npos);
  EXPECT_EQ(RateMeter().total().rate_hz, 0.0);
}

TEST(SpyModel, AWriterThatMatchedLateDoesNotDiluteTheTotalRate) {
  RateMeter m;
  for (int i = 0; i <= 100; ++i) m.add(1, 0.01 * i, 10);       // 100 Hz from t = 0
  for (int i = 0; i <= 50; ++i) m.add(2, 0.5 + 0.01 * i, 10);  // 100 Hz, but first heard at t = 0.5
  EXPECT_NEAR(m.total().rate_hz, 200.0, 1e-6);
}

TEST(SpyModel, LongArraysAreSummarisedUnlessFull) {
  nlohmann::json scan = {{"ranges", std::vector<double>(5760, 2.0)}, {"small", {1, 2, 3}}};
  scan["ranges"][7] = 9.5;
  const nlohmann::json s = summarized(scan);
  EXPECT_EQ(s["ranges"]["length"], 5760);
  EXPECT_EQ(s["ranges"]["first"].size(), 3u);
  EXPECT_DOUBLE_EQ(s["ranges"]["max"].get<double>(), 9.5);
  EXPECT_DOUBLE_EQ(s["ranges"]["min"].get<double>(), 2.0);
  EXPECT_EQ(s["small"], scan["small"]);
}

TEST(SpyModel, FieldsByDottedPath) {
  const nlohmann::json j = {{"position", {{"x", 1.5}}}, {"waypoints", {{{"y", 2.0}}, {{"y", 3.0}}}}};
  EXPECT_EQ(*field(j, "position.x"), 1.5);
  EXPECT_EQ(*field(j, "waypoints.1.y"), 3.0);
  EXPECT_EQ(*field(j, "position"), j["position"]);
  EXPECT_FALSE(field(j, "position.q"));
  EXPECT_FALSE(field(j, "waypoints.2"));
  EXPECT_FALSE(field(j, "waypoints.a"));
}

TEST(SpyModel, YamlLikeOutput) {
  const nlohmann::json j = {{"agent_id", 2},
                            {"header", {{"stamp", 1.25}, {"seq", 7}}},
                            {"rotor_speed", {1.0, 2.0}},
                            {"waypoints", {{{"x", 1.0}}}},
                            {"detail", "ok"},
                            {"bad", std::nan("")}};
  const std::string y = toYaml(j);
  EXPECT_NE(y.find("agent_id: 2\n"), std::string::npos) << y;
  EXPECT_NE(y.find("header:\n  seq: 7\n  stamp: 1.25\n"), std::string::npos) << y;
  EXPECT_NE(y.find("rotor_speed: [1, 2]\n"), std::string::npos) << y;
  EXPECT_NE(y.find("waypoints:\n  - x: 1\n"), std::string::npos) << y;
  EXPECT_NE(y.find("detail: ok\n"), std::string::npos) << y;
}

TEST(SpyModel, EveryTopicTypeBecomesJsonWithItsIdlNames) {
  Pose p;
  p.agent_id(3);
  p.header().stamp(1.5);
  p.header().seq(9);
  p.position().x(4.0);
  p.position_sigma(0.1);
  const nlohmann::json j = toJson(p);
  EXPECT_EQ(j["agent_id"], 3);
  EXPECT_EQ(j["header"]["seq"], 9);
  EXPECT_DOUBLE_EQ(j["position"]["x"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(j["orientation"]["w"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["position_sigma"].get<double>(), 0.1);

  Path path;
  path.waypoints({Vec3(), Vec3()});
  path.version(4);
  EXPECT_EQ(toJson(path)["waypoints"].size(), 2u);
  EXPECT_EQ(toJson(path)["version"], 4);
  Priority prio;
  prio.kind(PRIORITY_YIELD);
  prio.reason("because");
  EXPECT_EQ(toJson(prio)["kind"], "PRIORITY_YIELD");
  EXPECT_EQ(toJson(prio)["reason"], "because");
  Status st;
  st.state(AGENT_GOAL_REACHED);
  EXPECT_EQ(toJson(st)["state"], "AGENT_GOAL_REACHED");
  EXPECT_EQ(toJson(st)["mapping"]["histogram"].size(), 140u);
  Clock c;
  c.phase(PHASE_RUNNING);
  c.agents().resize(2);
  EXPECT_EQ(toJson(c)["phase"], "PHASE_RUNNING");
  EXPECT_EQ(toJson(c)["agents"].size(), 2u);
  GroundTruth g;
  g.state(VEHICLE_CRASHED);
  EXPECT_EQ(toJson(g)["state"], "VEHICLE_CRASHED");
  EXPECT_EQ(toJson(g)["rotor_speed"].size(), 4u);
  LidarScan s;
  s.ranges(std::vector<float>(100, 1.0f));
  EXPECT_EQ(toJson(s)["ranges"].size(), 100u);
  CollisionEvent e;
  e.kind(COLLISION_INTER_AGENT);
  EXPECT_EQ(toJson(e)["kind"], "COLLISION_INTER_AGENT");
  ControlCommand cmd;
  cmd.armed(true);
  EXPECT_EQ(toJson(cmd)["armed"], true);
  Trajectory t;
  t.order(6);
  EXPECT_EQ(toJson(t)["order"], 6);
  WorldDescription w;
  w.scenario("forest-3");
  ObstacleInfo tree;
  tree.shape(OBSTACLE_CYLINDER);
  tree.radius(0.4);
  w.obstacles({tree});
  w.agents(std::vector<AgentInfo>(3));
  const nlohmann::json wj = toJson(w);
  EXPECT_EQ(wj["scenario"], "forest-3");
  EXPECT_EQ(wj["obstacles"][0]["shape"], "OBSTACLE_CYLINDER");
  EXPECT_DOUBLE_EQ(wj["obstacles"][0]["radius"].get<double>(), 0.4);
  EXPECT_EQ(wj["agents"].size(), 3u);
}

// An agent's free text can hold any bytes; the spy shows them (invalid UTF-8 replaced) instead of throwing.
TEST(SpyModel, TextThatIsNotUtf8IsShownReplaced) {
  Status s;
  s.detail("waiting for \xf7 agent 2");
  const std::string shown = toJson(s).dump();
  EXPECT_NE(shown.find("waiting for \xef\xbf\xbd agent 2"), std::string::npos) << shown;
}

}  // namespace
}  // namespace swarm::spy
