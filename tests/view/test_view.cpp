// The live view against real clients: whole missions (swarm-world and swarm-agent processes over DDS) with
// swarm-view attached.
//   - Foxglove's reference client (@foxglove/ws-protocol under Node), five at once, subscribes to every channel
//     of a lockstep mission: every message validates against its channel's advertised schema, the vehicles'
//     transforms are the ground truth's positions, and ground_truth.csv is byte-identical to the same mission
//     flown with no viewer;
//   - the page in headless Chromium (playwright-core) during a realtime mission: it shows every vehicle where
//     the ground truth has it, its screenshot is not blank, and after the bridge is killed and started again it
//     shows the swarm again by itself.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <png.h>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <thread>

#include "common/core/process.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using nlohmann::json;

const std::string kNode = "node";
std::string script(const std::string& name) { return std::string(SKYSWARM_SOURCE_DIR) + "/tests/view/" + name; }

// swarm-view on `domain`, on `port` (0: any free one); returns it with the port it serves.
std::unique_ptr<ChildProcess> startView(int domain, int& port) {
  ChildProcess::Options o;
  o.capture_stdout = true;
  auto view = std::make_unique<ChildProcess>(
      std::vector<std::string>{test::binPath("swarm-view"), "--domain", std::to_string(domain), "--qos-profile",
                               "localhost-udp", "--port", std::to_string(port), "--log-level", "warn"},
      o);
  static const std::regex served(R"(swarm-view: http://127\.0\.0\.1:(\d+)/)");
  while (auto line = view->readLine(20s)) {
    std::smatch m;
    if (std::regex_search(*line, m, served)) {
      port = std::stoi(m[1]);
      return view;
    }
  }
  ADD_FAILURE() << "swarm-view never said where it serves";
  return view;
}

std::unique_ptr<ChildProcess> startNode(const std::vector<std::string>& args) {
  ChildProcess::Options o;
  o.capture_stdout = true;
  std::vector<std::string> argv = {kNode};
  argv.insert(argv.end(), args.begin(), args.end());
  return std::make_unique<ChildProcess>(argv, o);
}

// Waits for a line starting with `what` (false on EOF or timeout; the lines read are appended to `seen`).
bool waitForLine(ChildProcess& p, const std::string& what, std::chrono::milliseconds timeout, std::string& seen) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    auto line = p.readLine(left);
    if (!line) return false;
    seen += *line + "\n";
    if (line->rfind(what, 0) == 0) return true;
  }
  return false;
}

json readJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return json();
  return json::parse(in, nullptr, false);
}

// Ground truth positions by (agent id, sim time rounded to the tick).
std::map<std::pair<unsigned, long long>, test::GtRow> truthByTick(const std::string& csv) {
  std::map<std::pair<unsigned, long long>, test::GtRow> out;
  for (const test::GtRow& r : test::parseGroundTruth(csv)) out[{r.id, std::llround(r.t * 100)}] = r;
  return out;
}

// Every reported position (id, t, x, y, z) is where ground_truth.csv has that vehicle at t: the bridge draws
// the truth, so within rounding. Returns how many were checked.
int expectAtGroundTruth(const json& positions, const std::string& csv, const std::string& who) {
  const auto truth = truthByTick(csv);
  int checked = 0;
  for (const json& p : positions) {
    if (p["t"].get<double>() <= 0) continue;  // before the first tick (the world's starting states): no row yet
    const auto row = truth.find({p["id"].get<unsigned>(), std::llround(p["t"].get<double>() * 100)});
    if (row == truth.end()) {
      ADD_FAILURE() << who << ": no ground truth row for " << p.dump();
      continue;
    }
    const double d = std::hypot(row->second.x - p["x"].get<double>(), row->second.y - p["y"].get<double>(),
                                row->second.z - p["z"].get<double>());
    EXPECT_LT(d, 1e-6) << who << ": " << p.dump();
    ++checked;
  }
  return checked;
}

test::MissionSetup swap4() {
  test::MissionSetup s;
  s.scenario = std::string(SKYSWARM_TEST_DATA_DIR) + "/scenarios/swap_4.yaml";
  s.agent_binary = "swarm-agent";
  s.agents = 4;
  s.wall_timeout_s = 200;
  return s;
}

TEST(View, FiveReferenceClientsValidateEveryChannelAndTheLockstepRunIsUnchanged) {
  test::MissionSetup s = swap4();
  const test::MissionRun plain = test::runMission(s);
  ASSERT_EQ(plain.world_exit, 0) << plain.world_log;

  s.domain = test::claimDomain();
  int port = 0;
  auto view = startView(s.domain, port);
  ASSERT_GT(port, 0);
  const std::string dir = test::makeTempDir("skyswarm-view-clients");
  constexpr int kClients = 5;
  std::vector<std::unique_ptr<ChildProcess>> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.push_back(startNode({script("protocol_check.mjs"), "ws://127.0.0.1:" + std::to_string(port),
                                 dir + "/client" + std::to_string(i) + ".json", "150"}));
    std::string seen;
    ASSERT_TRUE(waitForLine(*clients.back(), "subscribed", 30s, seen)) << "client " << i << ": " << seen;
  }
  test::RunningMission m = test::startMission(s);
  const test::MissionRun watched = test::finishMission(m);
  for (auto& c : clients) EXPECT_EQ(c->wait(30s).value_or(-1), 0);
  view->stop();
  ASSERT_EQ(watched.world_exit, 0) << watched.world_log;
  EXPECT_TRUE(plain.ground_truth_csv == watched.ground_truth_csv) << "the viewers changed the lockstep run";

  for (int i = 0; i < kClients; ++i) {
    const std::string who = "client " + std::to_string(i);
    const json r = readJson(dir + "/client" + std::to_string(i) + ".json");
    ASSERT_TRUE(r.is_object()) << who;
    EXPECT_EQ(r["server"]["name"], "swarm-view");
    EXPECT_NE(std::find(r["server"]["capabilities"].begin(), r["server"]["capabilities"].end(), "time"),
              r["server"]["capabilities"].end());
    EXPECT_TRUE(r["invalid"].empty()) << who << ": " << r["invalid"].dump(1);
    std::set<std::string> schemas;
    for (const json& c : r["channels"]) schemas.insert(c["schemaName"].get<std::string>());
    for (const char* name : {"foxglove.SceneUpdate", "foxglove.FrameTransforms", "foxglove.PointCloud", "foxglove.Log",
                             "skyswarm.ViewSummary", "swarm::GroundTruth", "swarm::WorldDescription"}) {
      EXPECT_EQ(schemas.count(name), 1u) << who << " lacks a " << name << " channel";
    }
    // Every channel carried something: the mission writes every topic, and the bridge every one of its own;
    // but a safe mission has no collision.
    for (const auto& [topic, count] : r["counts"].items()) {
      if (topic == "swarm/collision") {
        EXPECT_EQ(count.get<int>(), 0) << who;
      } else {
        EXPECT_GT(count.get<int>(), 0) << who << ": nothing on " << topic;
      }
    }
    EXPECT_GT(r["times"].get<int>(), 0) << who << ": no time message";
    EXPECT_EQ(r["phases"].back(), "ended") << who;
    EXPECT_GT(expectAtGroundTruth(r["transforms"], watched.ground_truth_csv, who), 100) << who;
  }
}

// A screenshot that shows something: not one flat colour, and many pixels unlike the page's background.
void expectNotBlank(const std::string& png_path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  ASSERT_NE(png_image_begin_read_from_file(&image, png_path.c_str()), 0) << png_path << ": " << image.message;
  image.format = PNG_FORMAT_RGB;
  std::vector<png_byte> pixels(PNG_IMAGE_SIZE(image));
  ASSERT_NE(png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr), 0) << image.message;
  std::set<std::uint32_t> colours;
  std::size_t unlike_background = 0;
  const std::size_t n = pixels.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const png_byte* p = &pixels[3 * i];
    colours.insert((std::uint32_t{p[0]} << 16) | (std::uint32_t{p[1]} << 8) | p[2]);
    // The page's background is #1b1e23.
    if (std::abs(p[0] - 0x1b) + std::abs(p[1] - 0x1e) + std::abs(p[2] - 0x23) > 40) ++unlike_background;
  }
  EXPECT_GT(colours.size(), 200u) << png_path;
  EXPECT_GT(unlike_background, n / 50) << png_path << ": " << unlike_background << " of " << n << " pixels drawn";
}

TEST(View, ThePageInChromiumShowsEveryVehicleWhereTheGroundTruthIsAndComesBackAfterTheBridgeRestarts) {
  test::MissionSetup s;
  s.scenario = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/transition-4.yaml";
  s.agent_binary = "swarm-agent";
  s.agents = 4;
  s.world_args = {"--clock", "realtime"};
  s.wall_timeout_s = 200;
  s.domain = test::claimDomain();
  int port = 0;
  auto view = startView(s.domain, port);
  ASSERT_GT(port, 0);
  const std::string dir = test::makeTempDir("skyswarm-view-page");
  const std::string shot = std::string(SKYSWARM_SOURCE_DIR) + "/out/live-view.png";
  fs::create_directories(fs::path(shot).parent_path());
  test::RunningMission m = test::startMission(s);
  auto page = startNode({script("page_check.mjs"), "http://127.0.0.1:" + std::to_string(port) + "/", dir, "4", shot});
  std::string seen;
  const bool ready = waitForLine(*page, "ready", 90s, seen);
  // Kill the bridge, and start it again on the same port: the page must find it by itself.
  view->signal(SIGKILL);
  view->wait(5s);
  const bool disconnected = ready && waitForLine(*page, "disconnected", 30s, seen);
  int same_port = port;
  if (disconnected) view = startView(s.domain, same_port);
  const bool reconnected = disconnected && waitForLine(*page, "reconnected", 60s, seen);
  const test::MissionRun run = test::finishMission(m);
  EXPECT_EQ(page->wait(20s).value_or(-1), 0) << seen;
  view->stop();
  ASSERT_TRUE(ready) << seen;
  ASSERT_TRUE(disconnected) << seen;
  EXPECT_EQ(same_port, port);
  ASSERT_TRUE(reconnected) << seen;
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  test::expectRealtimeHeld(run.report);  // the bridge and the browser beside it never held the world back

  const json before = readJson(dir + "/page-before.json");
  const json after = readJson(dir + "/page-after.json");
  ASSERT_TRUE(before.is_object() && after.is_object());
  EXPECT_TRUE(before["problems"].empty()) << before["problems"].dump();
  EXPECT_EQ(before["vehicles"].size(), 4u) << before.dump();
  EXPECT_EQ(expectAtGroundTruth(before["vehicles"], run.ground_truth_csv, "page"), 4);
  EXPECT_EQ(expectAtGroundTruth(after["vehicles"], run.ground_truth_csv, "page after the restart"), 4);
  for (const char* id : {"obstacles", "goals", "bounds", "vehicle/1", "vehicle/4", "plan/1"}) {
    EXPECT_NE(std::find(before["entities"].begin(), before["entities"].end(), id), before["entities"].end())
        << "the page's scene lacks " << id;
  }
  EXPECT_EQ(before["summary"]["agents"].size(), 4u);
  expectNotBlank(shot);
}

// A recording opened in the page (through its file input) and scrubbed forward, then back: the page shows every
// vehicle where the recorded ground truth has it at that sim time, with the obstacles and the plans; a file that
// is not a recording is refused with the reason.
TEST(View, ThePageInChromiumOpensARecordingAndItsTimelineShowsTheSwarmAtTheTimeScrubbedTo) {
  const test::Launch recorded = test::runLaunch(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml",
                                                {"--no-plot", "--record"});
  ASSERT_EQ(recorded.exit, 0) << recorded.output;
  int port = 0;
  auto view = startView(test::claimDomain(), port);  // no swarm on its domain: the recording is all it shows
  ASSERT_GT(port, 0);
  const std::string dir = test::makeTempDir("skyswarm-view-recording");
  const std::string shot = dir + "/recording.png";
  auto page = startNode({script("recording_check.mjs"), "http://127.0.0.1:" + std::to_string(port) + "/",
                         recorded.out + "/recording.mcap", "3", "30", "12.5", dir, shot});
  std::string seen;
  const bool done = waitForLine(*page, "done", 240s, seen);
  EXPECT_EQ(page->wait(20s).value_or(-1), 0) << seen;
  view->stop();
  ASSERT_TRUE(done) << seen;

  const json refused = readJson(dir + "/refused.json");
  EXPECT_NE(refused["status"].get<std::string>().find("not an MCAP file"), std::string::npos) << refused.dump();
  EXPECT_TRUE(refused["recording"].is_null());
  const std::string csv = test::slurp(recorded.out + "/ground_truth.csv");
  for (const auto& [name, t] : {std::pair<std::string, double>{"at-T1.json", 30.0}, {"at-T2.json", 12.5}}) {
    const json at = readJson(dir + "/" + name);
    ASSERT_TRUE(at.is_object()) << name;
    EXPECT_TRUE(at["problems"].empty()) << at["problems"].dump();
    EXPECT_EQ(at["recording"]["name"], "recording.mcap");
    EXPECT_NEAR(at["recording"]["time"].get<double>(), t, 1e-9) << name;
    EXPECT_GT(at["recording"]["end"].get<double>(), 40.0);
    EXPECT_EQ(at["vehicles"].size(), 3u) << at.dump();
    EXPECT_EQ(expectAtGroundTruth(at["vehicles"], csv, "page at " + name), 3);
    for (const json& v : at["vehicles"]) EXPECT_NEAR(v["t"].get<double>(), t, 0.0501) << v.dump();
    for (const char* id : {"obstacles", "goals", "bounds", "vehicle/1", "vehicle/3", "plan/2"}) {
      EXPECT_NE(std::find(at["entities"].begin(), at["entities"].end(), id), at["entities"].end())
          << name << ": the page's scene lacks " << id;
    }
    EXPECT_NEAR(at["summary"]["sim_time"].get<double>(), t, 0.0501);
  }
  expectNotBlank(shot);
}

}  // namespace
}  // namespace swarm
