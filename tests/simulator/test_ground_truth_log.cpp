// The ground-truth log reads back what the world wrote, bit for bit; a tick the writer did not finish is left
// out; anything else that is wrong is named by file and line.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "simulator/report/ground_truth_log.hpp"
#include "tests/support/mission_runner.hpp"

namespace swarm::sim {
namespace {

Scenario twoVehicles() {
  Scenario sc;
  sc.name = "log";
  for (std::uint32_t id : {3u, 7u}) {
    AgentSpec a;
    a.id = id;
    sc.agents.push_back(a);
  }
  return sc;  // control at 100 Hz
}

VehicleState state(std::uint32_t id, double x, VehicleMode mode) {
  VehicleState s;
  s.id = id;
  s.position = {x, 1.0 / 3.0, 2.5};
  s.velocity = {0.1, -0.2, 1e-17};
  s.orientation = Eigen::Quaterniond(0.9, 0.1, 0.2, 0.3).normalized();
  s.mode = mode;
  return s;
}

std::string writeLog(const std::string& dir, const std::string& tail) {
  const std::string path = dir + "/ground_truth.csv";
  std::FILE* f = std::fopen(path.c_str(), "w");
  writeGroundTruthHeader(f);
  for (int tick = 1; tick <= 3; ++tick) {
    writeGroundTruthRow(f, tick * 0.01, state(3, tick * 0.1, VehicleMode::kFlying));
    writeGroundTruthRow(f, tick * 0.01, state(7, -tick * 0.1, tick == 3 ? VehicleMode::kFailsafe : VehicleMode::kLanded));
  }
  std::fputs(tail.c_str(), f);
  std::fclose(f);
  return path;
}

TEST(GroundTruthLog, ReadsBackWhatWasWrittenExactly) {
  const std::string path = writeLog(test::makeTempDir("skyswarm-gtlog"), "");
  const GroundTruthLog log = readGroundTruthLog(path, twoVehicles());
  ASSERT_EQ(log.ticks.size(), 3u);
  EXPECT_EQ(log.ticks[2].tick, 3u);
  const VehicleState want = state(7, -0.30000000000000004, VehicleMode::kFailsafe);
  const VehicleState& got = log.ticks[2].states[1];
  EXPECT_EQ(got.id, 7u);
  EXPECT_EQ(got.position, want.position);
  EXPECT_EQ(got.velocity, want.velocity);
  EXPECT_EQ(got.orientation.coeffs(), want.orientation.coeffs());
  EXPECT_EQ(got.mode, VehicleMode::kFailsafe);
  EXPECT_EQ(log.complete_bytes, std::ifstream(path, std::ios::ate | std::ios::binary).tellg());
}

TEST(GroundTruthLog, ATickTheWriterDidNotFinishIsLeftOut) {
  const std::string dir = test::makeTempDir("skyswarm-gtlog");
  const std::string full = writeLog(dir, "");
  const auto complete = std::ifstream(full, std::ios::ate | std::ios::binary).tellg();
  // One vehicle of tick 4, then half a line.
  const std::string path = writeLog(dir, "0.040000000000000001,3,0.4,0,1,0,0,0,1,0,0,0,flying\n0.04000,7,-0.4,0");
  const GroundTruthLog log = readGroundTruthLog(path, twoVehicles());
  EXPECT_EQ(log.ticks.size(), 3u);
  EXPECT_EQ(static_cast<std::streamoff>(log.complete_bytes), static_cast<std::streamoff>(complete));
}

TEST(GroundTruthLog, WhatIsWrongIsNamedByFileAndLine) {
  const std::string dir = test::makeTempDir("skyswarm-gtlog");
  const auto error = [&](const std::string& tail) {
    try {
      readGroundTruthLog(writeLog(dir, tail), twoVehicles());
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string at8 = dir + "/ground_truth.csv:8: ";
  EXPECT_EQ(error("0.04,3,0.4,0,1,0,0,0,1,0,0,0,hovering\n"), at8 + "unknown mode 'hovering'");
  EXPECT_EQ(error("0.04,3,nan,0,1,0,0,0,1,0,0,0,flying\n"), at8 + "a column is not a finite number");
  EXPECT_EQ(error("0.04,3,0.4\n"), at8 + "expected 13 columns, found 3");
  EXPECT_EQ(error("0.04,7,0.4,0,1,0,0,0,1,0,0,0,flying\n"), at8 + "expected vehicle 3, found 7");
  EXPECT_EQ(error("0.045,3,0.4,0,1,0,0,0,1,0,0,0,flying\n"),
            at8 + "t = 0.045 is not a tick of the scenario's control period");
  EXPECT_EQ(error("0.02,3,0.4,0,1,0,0,0,1,0,0,0,flying\n"), at8 + "tick out of order");
  EXPECT_EQ(error("0.04,3,0.4,0,1,0,0,0,1,0,0,0,flying\n0.05,7,0.4,0,1,0,0,0,1,0,0,0,flying\n"),
            dir + "/ground_truth.csv:9: tick 4 has only 1 of 2 vehicles");
  EXPECT_NE(error("").find("no error"), std::string::npos);
  try {
    readGroundTruthLog(dir + "/missing.csv", twoVehicles());
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), dir + "/missing.csv: cannot read it");
  }
}

}  // namespace
}  // namespace swarm::sim
