// deploy/make-compose: the compose file it writes for a shipped scenario and for a scenario file, the shipped
// deploy/compose.yaml kept equal to its output for the default mission, and a bad scenario refused.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "tests/support/mission_runner.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

namespace fs = std::filesystem;

const std::string kSource = SKYSWARM_SOURCE_DIR;

std::map<std::string, std::string> composeEnv(const std::string& image) {
  return {{"SWARM_WORLD", test::binPath("swarm-world")}, {"SKYSWARM_IMAGE", image}};
}

// The checked-in compose file is what the generator writes for the default scenario.
TEST(Compose, TheShippedFileIsTheGeneratorsOutputForTheDefaultMission) {
  std::string out;
  ASSERT_EQ(test::runCommand({kSource + "/deploy/make-compose", "forest-3", "-"}, &out, 30.0, composeEnv("skyswarm")),
            0)
      << out;
  EXPECT_EQ(out, test::slurp(kSource + "/deploy/compose.yaml"))
      << "deploy/compose.yaml is stale: run deploy/make-compose forest-3 deploy/compose.yaml";
}

TEST(Compose, AScenarioFileIsMountedAndABadOneIsRefused) {
  const std::string dir = test::makeTempDir("skyswarm-compose");
  const std::string scenario = kSource + "/scripts/scenarios/head-on-2.yaml";
  std::string out;
  ASSERT_EQ(test::runCommand({kSource + "/deploy/make-compose", scenario, dir + "/c.yaml", dir + "/out"}, &out, 30.0,
                             composeEnv("skyswarm")),
            0)
      << out;
  const std::string file = test::slurp(dir + "/c.yaml");
  EXPECT_NE(file.find("/scripts/scenarios/head-on-2.yaml:/scenario/head-on-2.yaml:ro"), std::string::npos) << file;
  EXPECT_NE(file.find("- ./out:/out"), std::string::npos) << file;
  EXPECT_NE(file.find("agent-2:"), std::string::npos) << file;
  EXPECT_EQ(file.find("agent-3:"), std::string::npos) << file;
  EXPECT_NE(file.find("internal: true"), std::string::npos) << file;

  const std::string bad = dir + "/bad.yaml";
  std::FILE* f = std::fopen(bad.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("name: bad\nagents: 3\n", f);
  std::fclose(f);
  EXPECT_EQ(test::runCommand({kSource + "/deploy/make-compose", bad, dir + "/bad-compose.yaml"}, &out, 30.0,
                             composeEnv("skyswarm")),
            2)
      << out;
  EXPECT_NE(out.find("bad.yaml"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/bad-compose.yaml"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace swarm
