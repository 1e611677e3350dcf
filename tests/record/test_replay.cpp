// Offline replay of one agent (swarm-agent --replay FILE --id K) from a recorded lockstep forest-3 mission:
// every agent's commands, poses, paths, priority messages and trajectories come out byte-identical; a changed
// optimiser weight diverges at a tick where the optimiser ran, with everything before it identical; a tick's
// planner internals are dumped and plotted; a file that cannot be replayed exits 2 and says why.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <regex>
#include <string>

#include "common/dds/topics.hpp"
#include "common/record/mcap.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using nlohmann::json;

class Replay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const test::Launch run = test::runLaunch(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml",
                                             {"--no-plot", "--record"});
    ASSERT_EQ(run.exit, 0) << run.output;
    file_ = new std::string(run.out + "/recording.mcap");
  }
  static void TearDownTestSuite() { delete file_; }

  struct Run {
    int exit;
    std::string output;
  };
  static Run replay(const std::vector<std::string>& args) {
    std::vector<std::string> cmd = {test::binPath("swarm-agent"), "--log-level", "warn"};
    cmd.insert(cmd.end(), args.begin(), args.end());
    Run r;
    r.exit = test::runCommand(cmd, &r.output, 120);
    return r;
  }
  // The tick of the recorded agent's first trajectory (the optimiser's first run).
  static std::uint64_t firstTrajectoryTick(std::uint32_t id) {
    const record::McapReader reader(*file_);
    double first = -1.0;
    reader.forEachMessage([&](const record::McapMessage& m) {
      const record::McapChannel& c = reader.summary().channels.at(m.channel_id);
      if (first >= 0 || c.topic != "swarm/trajectory" || c.metadata.at("agent_id") != std::to_string(id)) return;
      Trajectory t;
      if (dds::fromCdr(m.data, t)) first = t.header().stamp();
    });
    return static_cast<std::uint64_t>(std::llround(first / 0.01));
  }
  // The recording copied to `out` without the messages `drop` picks.
  static void copyWithout(const std::string& out,
                          const std::function<bool(const record::McapChannel&, const record::McapMessage&)>& drop) {
    const record::McapReader reader(*file_);
    const record::McapSummary& in = reader.summary();
    record::McapWriter w(out, in.profile, in.library);
    std::map<std::uint16_t, std::uint16_t> schemas, channels;
    for (const auto& [id, s] : in.schemas) {
      schemas[id] = w.addSchema(s.name, s.encoding, std::string(s.data.begin(), s.data.end()));
    }
    for (const auto& [id, c] : in.channels) {
      channels[id] = w.addChannel(schemas.at(c.schema_id), c.topic, c.message_encoding, c.metadata);
    }
    for (const record::McapAttachment& a : in.attachments) w.attach(a);
    for (const record::McapMetadata& m : in.metadata) w.addMetadata(m);
    reader.forEachMessage([&](const record::McapMessage& m) {
      if (drop(in.channels.at(m.channel_id), m)) return;
      record::McapMessage copy = m;
      copy.channel_id = channels.at(m.channel_id);
      w.write(copy);
    });
    w.close();
  }
  struct Divergence {
    std::uint64_t tick = 0;
    std::string topic, field;
  };
  static std::optional<Divergence> divergenceIn(const std::string& output) {
    std::smatch m;
    if (!std::regex_search(output, m,
                           std::regex(R"(diverges at tick (\d+) \(t = [0-9.]+ s\): (\S+) (\S+): recorded)"))) {
      return std::nullopt;
    }
    return Divergence{std::stoull(m[1]), m[2], m[3]};
  }
  static std::string* file_;
};
std::string* Replay::file_ = nullptr;

TEST_F(Replay, EveryAgentOfALockstepForest3RecordingReplaysByteIdentically) {
  for (const char* id : {"1", "2", "3"}) {
    const Run r = replay({"--replay", *file_, "--id", id});
    EXPECT_EQ(r.exit, 0) << r.output;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(
        r.output, m,
        std::regex(
            R"((\d+) ticks replayed, every output identical to the recording \((\d+) swarm/control, (\d+) swarm/path, (\d+) swarm/pose, (\d+) swarm/priority, (\d+) swarm/trajectory\))")))
        << r.output;
    EXPECT_GT(std::stoull(m[1]), 4000u) << "agent " << id;  // the whole flight (48 s at 100 Hz)
    // One command per tick, each byte-identical (exit 0). The recorder reads reliably, but it hears an agent's
    // writer only once discovery matched them, which nothing waits for: on a loaded host (a -j2 run beside the
    // Docker test) the first 9 of 4815 ticks' commands came before that, and are not compared. So are
    // commands its writer's history (keep last 16) replaced before a repair.
    EXPECT_LE(std::stoull(m[2]), std::stoull(m[1]));
    EXPECT_GE(std::stoull(m[2]) + 50, std::stoull(m[1])) << "agent " << id << ": commands missing\n" << r.output;
    EXPECT_GT(std::stoull(m[3]), 3u);
    EXPECT_GT(std::stoull(m[4]), 1000u);
    EXPECT_GT(std::stoull(m[6]), 40u) << "the optimiser ran";
  }
}

// A recorder may miss the very first running command (seen on a loaded CI host). In lockstep every running tick
// is answered once, so a later command's number says how many waiting ticks were answered before.
TEST_F(Replay, ARecordingWithoutTheFirstRunningCommandsStillReplaysExactly) {
  const std::string missing = test::makeTempDir("replay-missing") + "/recording.mcap";
  std::uint64_t first_running = 0, dropped = 0;
  copyWithout(missing, [&](const record::McapChannel& c, const record::McapMessage& m) {
    if (c.topic == "swarm/clock" && first_running == 0) {
      Clock k;
      if (dds::fromCdr(m.data, k) && k.phase() == PHASE_RUNNING) first_running = k.tick();
    }
    if (c.topic != "swarm/control" || c.metadata.at("agent_id") != "1" || first_running == 0) return false;
    ControlCommand k;
    const bool drop = dds::fromCdr(m.data, k) && k.tick() >= first_running && k.tick() < first_running + 3;
    dropped += drop ? 1 : 0;
    return drop;
  });
  ASSERT_EQ(dropped, 3u);
  const Run r = replay({"--replay", missing, "--id", "1"});
  EXPECT_EQ(r.exit, 0) << r.output;
  EXPECT_NE(r.output.find("every output identical to the recording"), std::string::npos) << r.output;
}

// λ_c weighs the reciprocal term, which is not zero only where a peer's trajectory comes near: the first
// divergence is at an optimiser tick after the first one, and nothing before it differs. A weight every
// optimisation uses (the jerk's) diverges at the very first optimiser run.
TEST_F(Replay, AChangedOptimiserWeightDivergesAtATickWhereTheOptimiserRan) {
  const Run lambda = replay({"--replay", *file_, "--id", "1", "--planner", "{lambda_c: 10}"});
  EXPECT_EQ(lambda.exit, 1) << lambda.output;
  const auto d = divergenceIn(lambda.output);
  ASSERT_TRUE(d) << lambda.output;
  EXPECT_EQ(d->topic, "swarm/trajectory") << lambda.output;
  EXPECT_EQ(d->field.rfind("control_points[", 0), 0u) << lambda.output;
  EXPECT_GT(d->tick, firstTrajectoryTick(1));
  // The optimiser ran at that tick (the dump is written only for a tick whose back end ran).
  const std::string dump = test::makeTempDir("replay-dump") + "/tick.json";
  const Run at =
      replay({"--replay", *file_, "--id", "1", "--dump-tick", std::to_string(d->tick * 0.01), "--dump-out", dump});
  ASSERT_EQ(at.exit, 0) << at.output;
  EXPECT_EQ(json::parse(test::slurp(dump))["tick"].get<std::uint64_t>(), d->tick);

  const Run jerk = replay({"--replay", *file_, "--id", "2", "--planner", "{optimizer: {jerk_weight: 0.5}}"});
  EXPECT_EQ(jerk.exit, 1) << jerk.output;
  const auto dj = divergenceIn(jerk.output);
  ASSERT_TRUE(dj) << jerk.output;
  EXPECT_EQ(dj->topic, "swarm/trajectory") << jerk.output;
  EXPECT_EQ(dj->tick, firstTrajectoryTick(2)) << jerk.output;
}

TEST_F(Replay, ATicksPlannerInternalsAreDumpedAndPlotted) {
  const std::string dir = test::makeTempDir("replay-dump");
  const Run r = replay({"--replay", *file_, "--id", "2", "--dump-tick", "12", "--dump-out", dir + "/tick.json"});
  ASSERT_EQ(r.exit, 0) << r.output;
  const json d = json::parse(test::slurp(dir + "/tick.json"));
  EXPECT_GE(d["time"].get<double>(), 12.0 - 1e-9);
  EXPECT_EQ(d["agent"], 2);
  const json& tree = d["front_end"]["tree"];
  EXPECT_GT(tree["nodes"].size(), 10u);
  EXPECT_EQ(tree["nodes"].size(), tree["parents"].size());
  EXPECT_EQ(tree["parents"][0], -1);
  EXPECT_GE(d["front_end"]["path"].size(), 2u);
  EXPECT_GE(d["guidance"].size(), 2u);
  EXPECT_FALSE(d["back_end"]["min_snap"].empty());
  const json& opt = d["back_end"]["optimizer"];
  EXPECT_EQ(opt["evaluation_costs"].size(), opt["evaluations"].get<std::size_t>());
  EXPECT_GT(opt["evaluations"].get<int>(), 0);
  for (const char* term : {"endpoint", "obstacle", "reciprocal", "quadratic", "limits"})
    EXPECT_TRUE(opt["terms"].contains(term));
  EXPECT_LE(opt["cost"].get<double>(), opt["initial_cost"].get<double>());
  EXPECT_EQ(d["peers"].size(), 2u);
  EXPECT_GT(d["grid"]["occupied"].size(), 10u) << "the agent had mapped trunks by then";

  std::string out;
  ASSERT_EQ(test::runCommand({"/usr/bin/python3", std::string(SKYSWARM_SOURCE_DIR) + "/scripts/plot_tick.py",
                              dir + "/tick.json", dir + "/tick.png"},
                             &out, 120),
            0)
      << out;
  EXPECT_GT(test::slurp(dir + "/tick.png").size(), 10000u);
}

TEST_F(Replay, AFileThatCannotBeReplayedExitsTwoAndSaysWhy) {
  const std::string dir = test::makeTempDir("replay-bad");
  { std::ofstream(dir + "/not.mcap") << "this is not a recording\n"; }
  Run r = replay({"--replay", dir + "/not.mcap", "--id", "1"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.output.find(dir + "/not.mcap: not a readable recording"), std::string::npos) << r.output;

  {  // A recording without the scenario.
    record::McapWriter w(dir + "/bare.mcap", "", "test");
    w.close();
  }
  r = replay({"--replay", dir + "/bare.mcap", "--id", "1"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.output.find("no scenario.yaml attachment"), std::string::npos) << r.output;

  {  // A recording whose second chunk was damaged: its CRC does not hold.
    std::string bytes = test::slurp(*file_);
    const record::McapReader reader(*file_);
    ASSERT_GT(reader.summary().chunks.size(), 2u);
    const std::uint64_t at = reader.summary().chunks[1].chunk_start_offset + 200;
    for (std::uint64_t i = at; i < at + 64; ++i) bytes[i] = static_cast<char>(~bytes[i]);
    std::ofstream(dir + "/damaged.mcap", std::ios::binary) << bytes;
  }
  r = replay({"--replay", dir + "/damaged.mcap", "--id", "1"});
  EXPECT_EQ(r.exit, 2) << r.output;
  EXPECT_NE(r.output.find("damaged.mcap"), std::string::npos) << r.output;

  r = replay({"--replay", *file_, "--id", "7"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.output.find("has no agent 7"), std::string::npos) << r.output;

  r = replay({"--replay", *file_, "--id", "1", "--planner", "{lambda_zz: 1}"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.output.find("planner.lambda_zz: unknown key"), std::string::npos) << r.output;

  r = replay({"--replay", *file_, "--id", "1", "--planner", "{lambda_c: -5}"});
  EXPECT_EQ(r.exit, 2);
  EXPECT_NE(r.output.find("planner.lambda_c"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace swarm
