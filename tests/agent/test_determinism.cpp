// Lockstep replays exactly: one 4-vehicle mission (swarm-world and four swarm-agent processes over DDS) flown
// several times, on different DDS domains, with both cores loaded by busy processes, and with the agents
// started in another order and at other moments, gives byte-identical ground_truth.csv every time. This is
// what breaks when an agent uses a sample newer than the one the world's clock listed for the tick, or lets a
// wall clock or an arrival order decide anything. And an in-process mission (the world's core and every
// agent's barrier and core in one process, no DDS) flies the same ground truth as the processes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "common/core/process.hpp"
#include "common/scenario/scenario.hpp"
#include "tests/support/in_process_mission.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"

namespace swarm {
namespace {

const std::string kScenario = std::string(SKYSWARM_TEST_DATA_DIR) + "/scenarios/swap_4.yaml";

test::MissionRun fly(std::vector<int> order, double interval_s) {
  test::MissionSetup s;
  s.scenario = kScenario;
  s.agent_binary = "swarm-agent";
  s.agents = 4;
  s.start_order = std::move(order);
  s.start_interval_s = interval_s;
  s.wall_timeout_s = 280.0;
  return runMission(s);
}

void expectFlown(const test::MissionRun& r, const char* what) {
  ASSERT_EQ(r.world_exit, 0) << what << "\n" << r.world_log;
  SCOPED_TRACE(what);
  test::expectSafeSuccess(r.report);
  EXPECT_GT(r.ground_truth_csv.size(), 1000u);
}

// The first line where two CSV texts differ, for the failure message.
std::string firstDifference(const std::string& a, const std::string& b) {
  std::size_t line = 1, start = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (a[i] != b[i]) {
      const std::size_t end_a = a.find('\n', i), end_b = b.find('\n', i);
      return "line " + std::to_string(line) + ":\n  " + a.substr(start, end_a - start) + "\n  " +
             b.substr(start, end_b - start);
    }
    if (a[i] == '\n') {
      ++line;
      start = i + 1;
    }
  }
  return a.size() == b.size() ? "none" : "one is a prefix of the other (line " + std::to_string(line) + ")";
}

TEST(Determinism, LockstepGroundTruthIsByteIdentical) {
  const test::MissionRun first = fly({1, 2, 3, 4}, 0.0);
  expectFlown(first, "first run");

  // Other domain (runMission claims a fresh one), agents started in reverse order, 0.4 s apart.
  const test::MissionRun reversed = fly({4, 3, 2, 1}, 0.4);
  expectFlown(reversed, "reversed start order");
  EXPECT_TRUE(first.ground_truth_csv == reversed.ground_truth_csv)
      << "reversed start order: first difference at "
      << firstDifference(first.ground_truth_csv, reversed.ground_truth_csv);

  // Both cores busy with processes that never yield, and yet another start order.
  std::vector<std::unique_ptr<ChildProcess>> hogs;
  const unsigned cores = std::max(2u, std::thread::hardware_concurrency());
  for (unsigned i = 0; i < cores; ++i) {
    hogs.push_back(std::make_unique<ChildProcess>(std::vector<std::string>{"/bin/sh", "-c", "while :; do :; done"},
                                                  ChildProcess::Options{}));
  }
  const test::MissionRun loaded = fly({3, 1, 4, 2}, 0.1);
  for (auto& h : hogs) h->stop(std::chrono::milliseconds(500));
  expectFlown(loaded, "under load");
  EXPECT_TRUE(first.ground_truth_csv == loaded.ground_truth_csv)
      << "under load: first difference at " << firstDifference(first.ground_truth_csv, loaded.ground_truth_csv);
}

// tests/support/in_process_mission drives WorldCore and the agents' barriers, cores and samples with no copied
// loop: what it flies is what the processes fly, byte for byte. (A copied loop once ended missions on its own
// rule and fed the cores differently; this is what catches that.)
TEST(Determinism, Forest3FlownInProcessAndOverDdsHasByteIdenticalGroundTruth) {
  const std::string scenario = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml";
  test::MissionSetup s;
  s.scenario = scenario;
  s.agent_binary = "swarm-agent";
  s.agents = 3;
  s.wall_timeout_s = 280.0;
  const test::MissionRun dds = runMission(s);
  expectFlown(dds, "over DDS");

  const std::string dir = ::testing::TempDir() + "/in_process_forest3";
  std::filesystem::remove_all(dir);
  test::InProcessOptions options;
  options.out_dir = dir;
  const test::InProcessResult in_process = test::flyInProcess(loadScenarioFile(scenario), options);
  EXPECT_TRUE(in_process.success) << in_process.end_reason;
  std::ifstream f(dir + "/ground_truth.csv");
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_GT(text.str().size(), 1000u);
  EXPECT_TRUE(dds.ground_truth_csv == text.str())
      << "first difference at " << firstDifference(dds.ground_truth_csv, text.str());
  EXPECT_EQ(in_process.report["end_reason"], dds.report["end_reason"]);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace swarm
