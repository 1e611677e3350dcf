// The runtime stage of deploy/Dockerfile where no Docker engine can run (CI): the packages it installs
// (deploy/runtime-packages, from ldd) go into a debootstrapped Debian 12 root as that stage installs them, and
// the installed tree is copied in (deploy/make-runtime-root); then head-on-2 flies there, chrooted in a mount
// namespace of its own (deploy/in-root). A shared library the list misses stops the mission at its first exec;
// the flight must be the host's, byte for byte (lockstep depends on neither the machine nor the layout of its
// packages). The root is kept in the build tree (build/runtime-root) for the next run.
// Two tests, so that ctest makes the root beside other tests and flies the mission under the mission lock:
// RuntimeRoot.ItsRootIsMade is the fixture of RuntimeRoot.HeadOn2Flies... (tests/CMakeLists.txt).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

namespace fs = std::filesystem;

const std::string kSource = SKYSWARM_SOURCE_DIR;
const std::string kRoot = std::string(SKYSWARM_BUILD_DIR) + "/runtime-root";

TEST(RuntimeRoot, ItsRootIsMadeFromTheRuntimePackagesAndTheInstalledTree) {
  ASSERT_EQ(geteuid(), 0u) << "the runtime-root label needs root (CI runs as root): debootstrap, unshare, chroot";
  const std::string prefix = test::makeTempDir("skyswarm-runtime-prefix");
  std::string out;
  ASSERT_EQ(test::runCommand({"cmake", "--install", SKYSWARM_BUILD_DIR, "--prefix", prefix, "--strip"}, &out, 300.0), 0)
      << out;
  const int made = test::runCommand({kSource + "/deploy/make-runtime-root", kRoot, prefix}, &out, 1500.0);
  std::printf("%s", out.c_str());
  EXPECT_EQ(made, 0);
  fs::remove_all(prefix);
}

TEST(RuntimeRoot, HeadOn2FliesInItAsOnTheHost) {
  ASSERT_TRUE(fs::exists(kRoot + "/opt/skyswarm/bin/swarm-launch"))
      << kRoot << " has no installed tree: RuntimeRoot.ItsRootIsMadeFromTheRuntimePackagesAndTheInstalledTree first";
  const std::string run = "head-on-2-" + std::to_string(getpid());
  fs::remove_all(kRoot + "/out/" + run);
  std::string out;
  const int in_root = test::runCommand({kSource + "/deploy/in-root", kRoot, "swarm-launch", "head-on-2", "--no-plot",
                                        "--out", "/out/" + run, "--domain", std::to_string(test::claimDomain())},
                                       &out, 300.0);
  ASSERT_EQ(in_root, 0) << out;
  const nlohmann::json report = nlohmann::json::parse(test::slurp(kRoot + "/out/" + run + "/report.json"));
  test::expectSafeSuccess(report);
  EXPECT_EQ(report["inputs"].value("scenario_file", ""), "/opt/skyswarm/share/skyswarm/scenarios/head-on-2.yaml");

  const test::Launch host = test::runLaunch("head-on-2", {"--no-plot"});
  ASSERT_EQ(host.exit, 0) << host.output;
  const std::string here = test::slurp(host.out + "/ground_truth.csv");
  ASSERT_FALSE(here.empty());
  EXPECT_TRUE(here == test::slurp(kRoot + "/out/" + run + "/ground_truth.csv"))
      << "head-on-2 flew differently in the runtime root";
  fs::remove_all(kRoot + "/out/" + run);
}

}  // namespace
}  // namespace swarm
