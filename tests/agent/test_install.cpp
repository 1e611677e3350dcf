// cmake --install: the binaries, the QoS file, the plot script and the shipped scenarios land in an FHS layout
// and are found relative to the installed binary. The prefix is moved after installing, so nothing may point
// into the build or the source tree: the installed launcher flies a shipped scenario by name, the report names
// the QoS and scenario files the world read, and the plot is drawn.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "common/core/process.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) { return test::slurp(p.string()); }

TEST(Install, TheInstalledTreeIsRelocatableAndFliesAShippedScenario) {
  const fs::path tmp = test::makeTempDir("skyswarm-install");
  ChildProcess::Options quiet;
  quiet.stdout_file = (tmp / "install.log").string();
  ChildProcess install({"cmake", "--install", SKYSWARM_BUILD_DIR, "--prefix", (tmp / "a").string()}, quiet);
  ASSERT_EQ(install.wait(std::chrono::seconds(120)), 0) << slurp(tmp / "install.log");
  for (const char* f : {"bin/swarm-world", "bin/swarm-agent", "bin/swarm-launch", "bin/swarm-spy",
                        "share/skyswarm/qos/skyswarm_qos.xml", "share/skyswarm/plot_mission.py", "share/skyswarm/plot_tick.py",
                        "share/skyswarm/make-certs",
                        "share/skyswarm/scenarios/forest-3.yaml", "share/skyswarm/scenarios/head-on-2.yaml"}) {
    EXPECT_TRUE(fs::exists(tmp / "a" / f)) << f;
  }
  fs::rename(tmp / "a", tmp / "b");

  const fs::path out = tmp / "out";
  ChildProcess::Options o;
  o.stdout_file = (tmp / "launch.log").string();
  o.env = {{"SWARM_QOS_FILE", ""}, {"FASTRTPS_DEFAULT_PROFILES_FILE", ""}};
  ChildProcess launch({(tmp / "b/bin/swarm-launch").string(), "head-on-2", "--out", out.string(), "--domain",
                       std::to_string(test::claimDomain())},
                      o);
  ASSERT_EQ(launch.wait(std::chrono::seconds(300)), 0) << slurp(tmp / "launch.log");
  const nlohmann::json report = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_TRUE(report.value("success", false));
  EXPECT_EQ(report["inputs"].value("qos_file", ""), (tmp / "b/share/skyswarm/qos/skyswarm_qos.xml").string());
  EXPECT_EQ(report["inputs"].value("scenario_file", ""), (tmp / "b/share/skyswarm/scenarios/head-on-2.yaml").string());
  EXPECT_TRUE(fs::exists(out / "trajectories.png")) << slurp(out / "logs/plot.log");
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace swarm
