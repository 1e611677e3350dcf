// Recording (swarm-spy record, swarm-launch --record): a recorded lockstep mission flies byte for byte as an
// unrecorded one; the file is read by the format's own TypeScript reader (@mcap/core, through its summary and
// indexes; schemas parsed by @foxglove/omgidl-parser, messages decoded by @foxglove/omgidl-serialization) to the
// values the spy's JSON gives for the same bytes; a recorder killed mid-recording leaves a file that reads up
// to its last whole chunk.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "common/core/process.hpp"
#include "common/dds/writer.hpp"
#include "common/record/mcap.hpp"
#include "spy/idl_json.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

std::string script(const std::string& name) { return std::string(SKYSWARM_SOURCE_DIR) + "/tests/record/" + name; }

// The spy's JSON (swarm-spy echo --json) of a recorded message, decoded with the type support of its topic.
template <class T>
json spyJson(const record::Bytes& cdr) {
  T sample;
  if (!dds::fromCdr(cdr, sample)) return nullptr;
  return spy::toJson(sample);
}

json spyJsonOf(const std::string& topic, const record::Bytes& cdr) {
  if (topic == "swarm/clock") return spyJson<Clock>(cdr);
  if (topic == "swarm/ground_truth") return spyJson<GroundTruth>(cdr);
  if (topic == "swarm/lidar") return spyJson<LidarScan>(cdr);
  if (topic == "swarm/control") return spyJson<ControlCommand>(cdr);
  if (topic == "swarm/collision") return spyJson<CollisionEvent>(cdr);
  if (topic == "swarm/pose") return spyJson<Pose>(cdr);
  if (topic == "swarm/path") return spyJson<Path>(cdr);
  if (topic == "swarm/priority") return spyJson<Priority>(cdr);
  if (topic == "swarm/trajectory") return spyJson<Trajectory>(cdr);
  if (topic == "swarm/status") return spyJson<Status>(cdr);
  if (topic == "swarm/world") return spyJson<WorldDescription>(cdr);
  if (topic == "swarm/fleet") return spyJson<FleetTruth>(cdr);
  return nullptr;
}

// Whether the decoder's value is the spy's: numbers equal (64-bit integers come as decimal strings from the
// decoder), enums as the spy's names or the decoder's ordinals, strings equal, the same members. Returns the
// first difference ("" when none).
std::string difference(const json& spy, const json& other, const std::string& at = "") {
  if (spy.is_number() || (other.is_string() && spy.is_number())) {
    const double a = spy.get<double>();
    const double b = other.is_string() ? std::stod(other.get<std::string>()) : other.is_number() ? other.get<double>() : NAN;
    return a == b || std::fabs(a - b) <= 1e-6 * std::max(1.0, std::fabs(a)) ? "" : at + ": " + spy.dump() + " vs " + other.dump();
  }
  if (spy.is_string()) {
    if (other.is_string()) return spy == other ? "" : at + ": " + spy.dump() + " vs " + other.dump();
    return other.is_number_integer() ? "" : at + ": enum " + spy.dump() + " vs " + other.dump();  // an enum
  }
  if (spy.is_boolean()) return spy == other ? "" : at + ": " + spy.dump() + " vs " + other.dump();
  if (spy.is_array()) {
    if (!other.is_array() || other.size() != spy.size()) return at + ": arrays of " + std::to_string(spy.size());
    for (std::size_t i = 0; i < spy.size(); ++i) {
      if (auto d = difference(spy[i], other[i], at + "." + std::to_string(i)); !d.empty()) return d;
    }
    return "";
  }
  if (spy.is_object()) {
    if (!other.is_object()) return at + ": not an object";
    for (const auto& [k, v] : spy.items()) {
      if (!other.contains(k)) return at + "." + k + ": missing";
      if (auto d = difference(v, other[k], at + "." + k); !d.empty()) return d;
    }
    return other.size() == spy.size() ? "" : at + ": other members";
  }
  return spy == other ? "" : at + ": " + spy.dump() + " vs " + other.dump();
}

TEST(Record, ARecordedLockstepMissionIsUnchangedAndItsFileReadsInTheFormatsOwnReader) {
  const std::string scenario = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml";
  const test::Launch plain = test::runLaunch(scenario, {"--no-plot"});
  ASSERT_EQ(plain.exit, 0) << plain.output;
  const test::Launch recorded = test::runLaunch(scenario, {"--no-plot", "--record"});
  ASSERT_EQ(recorded.exit, 0) << recorded.output;
  EXPECT_TRUE(test::slurp(plain.out + "/ground_truth.csv") == test::slurp(recorded.out + "/ground_truth.csv"))
      << "the recorder changed the lockstep run";

  const std::string file = recorded.out + "/recording.mcap";
  const record::McapReader ours(file);
  const record::McapSummary& s = ours.summary();
  ASSERT_TRUE(s.complete) << s.problem;
  ASSERT_EQ(s.attachments.size(), 1u);
  EXPECT_EQ(s.attachments[0].name, "scenario.yaml");
  EXPECT_EQ(std::string(s.attachments[0].data.begin(), s.attachments[0].data.end()), test::slurp(scenario));
  ASSERT_EQ(s.metadata.size(), 1u);
  EXPECT_EQ(s.metadata[0].metadata.at("qos_profile"), "localhost-udp");
  std::map<std::string, std::uint64_t> per_topic;
  for (const auto& [id, c] : s.channels) per_topic[c.topic] += s.statistics.channel_message_counts.count(id) ? s.statistics.channel_message_counts.at(id) : 0;
  for (const char* t : {"swarm/clock", "swarm/ground_truth", "swarm/lidar", "swarm/control", "swarm/pose", "swarm/path",
                        "swarm/trajectory", "swarm/status", "swarm/world", "swarm/fleet"}) {
    EXPECT_GT(per_topic[t], 0u) << t;
  }
  for (const auto& [id, c] : s.channels) {
    EXPECT_EQ(c.message_encoding, "cdr");
    EXPECT_EQ(s.schemas.at(c.schema_id).encoding, "omgidl");
    const std::string agent = c.metadata.at("agent_id");
    const bool per_agent = c.topic != "swarm/clock" && c.topic != "swarm/world" && c.topic != "swarm/fleet" &&
                           c.topic != "swarm/collision";
    EXPECT_EQ(c.metadata.at("partition"), per_agent ? "agent-" + agent : "") << c.topic;
    EXPECT_FALSE(c.metadata.at("writer").empty());
  }

  // The outside reader: every message decodes, and the first three of every channel decode to the spy's values.
  const std::uint64_t from = s.statistics.message_start_time + 2'000'000'000ull, to = from + 300'000'000ull;
  std::string text;
  const int status = test::runCommand({"node", script("mcap_check.mjs"), file, "--dump", "3", "--seek",
                                       std::to_string(from), std::to_string(to)},
                                      &text, 120);
  ASSERT_EQ(status, 0) << text;
  const json out = json::parse(text.substr(text.find('{')));
  EXPECT_EQ(out["statistics"]["messageCount"], std::to_string(s.statistics.message_count));
  std::uint64_t decoded = 0;
  for (const auto& [topic, n] : out["decoded"].items()) decoded += n.get<std::uint64_t>();
  EXPECT_EQ(decoded, s.statistics.message_count);
  EXPECT_EQ(out["chunks"].get<std::size_t>(), s.chunks.size());
  EXPECT_EQ(out["attachments"][0]["text"], test::slurp(scenario));
  std::map<std::uint16_t, std::vector<record::McapMessage>> firsts;
  ours.forEachMessage([&](const record::McapMessage& m) {
    if (firsts[m.channel_id].size() < 3) firsts[m.channel_id].push_back(m);
  });
  int compared = 0;
  for (const auto& [id, messages] : firsts) {
    const std::string topic = s.channels.at(id).topic;
    const json& theirs = out["samples"][std::to_string(id)];
    ASSERT_EQ(theirs.size(), messages.size()) << topic;
    for (std::size_t k = 0; k < messages.size(); ++k) {
      EXPECT_EQ(theirs[k]["logTime"], std::to_string(messages[k].log_time)) << topic;
      const json mine = spyJsonOf(topic, messages[k].data);
      ASSERT_FALSE(mine.is_null()) << topic;
      EXPECT_EQ(difference(mine, theirs[k]["value"]), "") << topic << " #" << k;
      ++compared;
    }
  }
  EXPECT_GT(compared, 30);
  // A seek through the summary's chunk index gives the messages of that time.
  std::vector<std::string> in_range;
  ours.forEachMessage([&](const record::McapMessage& m) { in_range.push_back(std::to_string(m.log_time)); },
                      std::make_pair(from, to));
  std::sort(in_range.begin(), in_range.end());
  std::vector<std::string> seek = out["seek"].get<std::vector<std::string>>();
  std::sort(seek.begin(), seek.end());
  EXPECT_GT(seek.size(), 100u);
  EXPECT_EQ(seek, in_range);
}

// swarm-spy play writes a recording back onto a domain; recorded again, it gives the same messages: per topic
// and agent, the same CDR bytes in the same order.
TEST(Record, ARecordingPlayedBackAndRecordedAgainGivesTheSameMessages) {
  const test::Launch mission =
      test::runLaunch(test::dataPath("scenarios/open_3.yaml"), {"--no-plot", "--record"});
  ASSERT_EQ(mission.exit, 0) << mission.output;
  const std::string original = mission.out + "/recording.mcap";
  const std::string again = mission.out + "/again.mcap";
  const std::string domain = std::to_string(test::claimDomain());
  ChildProcess::Options o;
  o.capture_stdout = true;
  ChildProcess recorder({test::binPath("swarm-spy"), "record", "--domain", domain, "--qos-profile", "localhost", "--out",
                         again},
                        o);
  ASSERT_TRUE(recorder.readLine(20s).has_value());
  std::string played;
  ASSERT_EQ(test::runCommand({test::binPath("swarm-spy"), "play", original, "--domain", domain, "--qos-profile",
                              "localhost", "--rate", "2"},
                             &played, 120),
            0)
      << played;
  recorder.stop();
  const auto messages = [](const std::string& file) {
    const record::McapReader r(file);
    std::map<std::pair<std::string, std::string>, std::vector<record::Bytes>> by;  // topic, agent
    r.forEachMessage([&](const record::McapMessage& m) {
      const record::McapChannel& c = r.summary().channels.at(m.channel_id);
      by[{c.topic, c.metadata.at("agent_id")}].push_back(m.data);
    });
    return by;
  };
  const auto before = messages(original);
  const auto after = messages(again);
  ASSERT_EQ(after.size(), before.size());
  std::size_t total = 0;
  for (const auto& [key, list] : before) {
    ASSERT_TRUE(after.count(key)) << key.first << " of agent " << key.second;
    EXPECT_EQ(after.at(key).size(), list.size()) << key.first << " of agent " << key.second;
    EXPECT_TRUE(after.at(key) == list) << key.first << " of agent " << key.second;
    total += list.size();
  }
  EXPECT_GT(total, 5000u);
  // A file that is not a recording is bad input.
  std::string out;
  EXPECT_EQ(test::runCommand({test::binPath("swarm-spy"), "play", test::dataPath("scenarios/open_3.yaml"), "--domain",
                              domain},
                             &out, 30),
            2)
      << out;
  EXPECT_NE(out.find("not an MCAP file"), std::string::npos) << out;
  // Nor is a recording that cannot be made.
  EXPECT_EQ(test::runCommand({test::binPath("swarm-spy"), "record", "--out", "/nonexistent-dir/x.mcap", "--domain",
                              domain, "--duration", "1"},
                             &out, 30),
            2)
      << out;
  EXPECT_NE(out.find("/nonexistent-dir/x.mcap: cannot be created"), std::string::npos) << out;
}

// A recorder killed (SIGKILL: no summary written) leaves what it had flushed: every chunk closed before the
// kill reads, and the reader says where the file ends.
TEST(Record, ARecorderKilledMidRecordingLeavesAFileThatReadsUpToItsLastWholeChunk) {
  const int domain = test::claimDomain();
  const std::string file = test::makeTempDir("skyswarm-record") + "/killed.mcap";
  ChildProcess::Options o;
  o.capture_stdout = true;
  ChildProcess recorder({test::binPath("swarm-spy"), "record", "--domain", std::to_string(domain), "--qos-profile",
                         "localhost-udp", "--out", file},
                        o);
  ASSERT_TRUE(recorder.readLine(20s).has_value());  // "recording ..."
  dds::DdsOptions d;
  d.resolve(domain, "localhost-udp", "");
  dds::Participant participant(d, "test_record_poses");
  dds::Writer<Pose> poses(participant, 1);
  for (int i = 0; i < 400 && poses.matchedReaders() == 0; ++i) std::this_thread::sleep_for(50ms);
  ASSERT_GE(poses.matchedReaders(), 1) << "the recorder never matched";
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t seq = 0;
  while (std::chrono::steady_clock::now() - t0 < 4500ms) {
    Pose p;
    p.agent_id(1);
    p.header().seq(++seq);
    p.header().stamp(0.01 * static_cast<double>(seq));
    p.position().x(0.01 * static_cast<double>(seq));
    poses.write(p);
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(::kill(recorder.pid(), SIGKILL), 0);
  recorder.wait(10s);
  const record::McapReader r(file);
  const record::McapSummary& s = r.summary();
  EXPECT_FALSE(s.complete);
  EXPECT_FALSE(s.problem.empty());
  EXPECT_GE(s.statistics.chunk_count, 2u) << s.problem;  // a chunk per second of log time
  EXPECT_GE(s.readable_bytes, 8u);
  std::uint64_t read = 0, last_seq = 0;
  r.forEachMessage([&](const record::McapMessage& m) {
    ++read;
    const json j = spyJsonOf("swarm/pose", m.data);
    EXPECT_GT(j["header"]["seq"].get<std::uint64_t>(), last_seq);
    last_seq = j["header"]["seq"].get<std::uint64_t>();
  });
  EXPECT_GE(read, 150u) << s.problem;  // at least the first two seconds' poses
  EXPECT_LT(last_seq, seq);            // the open chunk is lost
}

}  // namespace
}  // namespace swarm
