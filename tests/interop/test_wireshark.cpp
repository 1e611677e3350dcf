// Wireshark reads the wire: tshark captures loopback while swarm-launch flies a mission with the UDP-only
// profile (`--qos-profile localhost-udp`, which the launcher passes on to every process it starts; with shared
// memory nothing would cross loopback), then decodes the capture. From the discovery data (SEDP) it learns
// each writer's GUID with its topic and type name; every RTPS DATA (or DATA_FRAG) submessage is then matched
// to its writer, and every topic a mission uses must have carried data. swarm/collision is announced but
// carries data only when something collides, which this mission must not.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "common/core/process.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, sep)) out.push_back(item);
  return out;
}

using test::slurp;

// tshark -r FILE -Y FILTER -T fields -e ... : one line per packet, fields separated by '|', repeated fields
// by ','.
std::vector<std::string> fields(const std::string& capture, const std::string& filter,
                                const std::vector<std::string>& names) {
  std::vector<std::string> cmd = {"tshark", "-r", capture, "-Y", filter, "-T", "fields", "-E", "separator=|"};
  for (const std::string& n : names) cmd.insert(cmd.end(), {"-e", n});
  ChildProcess::Options o;
  o.capture_stdout = true;
  ChildProcess p(cmd, o);
  std::vector<std::string> lines;
  while (auto line = p.readLine(120s)) lines.push_back(*line);
  p.wait(10s);
  return lines;
}

TEST(Wireshark, EveryTopicOfAMissionIsDecodedFromACaptureWithItsWriterMatchedFromDiscovery) {
  const int domain = test::claimDomain();
  // RTPS port mapping: every port of a domain is in [7400 + 250 d, 7400 + 250 d + 249].
  const int base = 7400 + 250 * domain;
  const std::string dir = test::makeTempDir("skyswarm-tshark");
  const std::string capture = dir + "/mission.pcapng";
  ChildProcess::Options o;
  o.stdout_file = dir + "/tshark.log";
  // 16 kB of each packet keep all of every packet but the scans (whose first submessage header is enough),
  // discovery's bundles of endpoint announcements included.
  ChildProcess tshark({"tshark", "-i", "lo", "-s", "16384", "-f",
                       "udp portrange " + std::to_string(base) + "-" + std::to_string(base + 249), "-w", capture},
                      o);
  for (int i = 0; i < 100 && slurp(dir + "/tshark.log").find("Capturing on") == std::string::npos; ++i) {
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_NE(slurp(dir + "/tshark.log").find("Capturing on"), std::string::npos) << slurp(dir + "/tshark.log");
  const test::Launch l = test::runLaunch(std::string(SKYSWARM_TEST_DATA_DIR) + "/scenarios/open_3.yaml",
                                         {"--no-plot", "--qos-profile", "localhost-udp"}, 240, domain);
  std::this_thread::sleep_for(500ms);
  tshark.signal(SIGINT);  // tshark closes the file on SIGINT
  tshark.wait(10s);
  tshark.stop();
  ASSERT_EQ(l.exit, 0) << l.output;

  // Discovery: writer GUID -> topic (entity kinds 0x02 and 0x03 are user writers).
  std::map<std::string, std::string> topic_of;
  std::map<std::string, std::string> type_of;
  for (const std::string& line : fields(capture, "rtps.param.endpoint_guid && rtps.param.topicName",
                                        {"rtps.param.endpoint_guid", "rtps.param.topicName", "rtps.param.typeName"})) {
    const std::vector<std::string> f = split(line, '|');
    if (f.size() < 3) continue;
    const auto guids = split(f[0], ','), topics = split(f[1], ','), types = split(f[2], ',');
    if (guids.size() != topics.size() || guids.size() != types.size()) continue;  // not one SEDP sample each
    for (std::size_t i = 0; i < guids.size(); ++i) {
      const std::string kind = guids[i].substr(guids[i].size() - 2);
      if (kind == "02" || kind == "03") {
        topic_of[guids[i]] = topics[i];
        type_of[topics[i]] = types[i];
      }
    }
  }
  // Data: walk each packet's submessages; those that name a writer consume one wrEntityId.
  const std::set<std::string> names_writer = {"0x06", "0x07", "0x08", "0x12", "0x13", "0x15", "0x16"};
  std::map<std::string, int> data_per_topic;
  int unmatched = 0;
  for (const std::string& line : fields(capture, "rtps.sm.id == 0x15 || rtps.sm.id == 0x16",
                                        {"rtps.guidPrefix.src", "rtps.sm.id", "rtps.sm.wrEntityId"})) {
    const std::vector<std::string> f = split(line, '|');
    if (f.size() < 3) continue;
    const auto ids = split(f[1], ','), writers = split(f[2], ',');
    std::size_t w = 0;
    for (const std::string& id : ids) {
      if (names_writer.count(id) == 0) continue;
      if (w >= writers.size()) break;
      const std::string writer = writers[w++];
      if (id != "0x15" && id != "0x16") continue;
      const std::string entity = writer.substr(2);                         // "0x00000102" -> "00000102"
      if (entity.substr(6) == "c2" || entity.substr(6) == "c3") continue;  // built-in (discovery, liveliness)
      const auto t = topic_of.find(f[0] + entity);
      if (t == topic_of.end()) {
        ++unmatched;
      } else {
        ++data_per_topic[t->second];
      }
    }
  }
  const std::map<std::string, std::string> expected = {
      {"swarm/clock", "swarm::Clock"},       {"swarm/ground_truth", "swarm::GroundTruth"},
      {"swarm/lidar", "swarm::LidarScan"},   {"swarm/control", "swarm::ControlCommand"},
      {"swarm/pose", "swarm::Pose"},         {"swarm/path", "swarm::Path"},
      {"swarm/priority", "swarm::Priority"}, {"swarm/trajectory", "swarm::Trajectory"},
      {"swarm/status", "swarm::Status"},     {"swarm/collision", "swarm::CollisionEvent"}};
  for (const auto& [topic, type] : expected) {
    EXPECT_EQ(type_of[topic], type) << topic << " was not announced with its type";
    if (topic != "swarm/collision") {
      EXPECT_GT(data_per_topic[topic], 0) << "no DATA on " << topic;
    }
  }
  for (const auto& [topic, n] : data_per_topic) std::printf("%s: %d DATA submessages\n", topic.c_str(), n);
  std::printf("%zu writers announced, %d DATA submessages from unannounced writers\n", topic_of.size(), unmatched);
  EXPECT_EQ(data_per_topic["swarm/collision"], 0) << "the mission had a collision";
  EXPECT_GT(data_per_topic["swarm/control"], 1000);  // 3 agents x 100 Hz for ~14 s of sim time
  EXPECT_LT(unmatched, data_per_topic["swarm/control"] / 100) << "DATA from writers discovery never announced";
  std::filesystem::remove_all(dir);  // tens of MB
}

}  // namespace
}  // namespace swarm
