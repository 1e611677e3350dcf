// Containers: the image of deploy/Dockerfile, and the swarm brought up by docker compose from the file that
// deploy/make-compose writes, as a user does. The engine is installed (Debian's docker.io and docker-compose)
// and started when none answers, with its iptables rules on, so that the compose network's `internal: true`
// holds; a daemon the test starts keeps its images under a data root of its own and is stopped by pid at the
// end. Without a registry the base image comes from deploy/make-base-image. Every container, network and image
// the test makes is removed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/core/process.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

namespace fs = std::filesystem;

const std::string kSource = SKYSWARM_SOURCE_DIR;

std::set<std::string> lines(const std::string& text) {
  std::set<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.insert(line);
  }
  return out;
}

std::map<std::string, std::string> composeEnv(const std::string& image) {
  return {{"SWARM_WORLD", test::binPath("swarm-world")}, {"SKYSWARM_IMAGE", image}};
}

// A Docker engine for the test: the one that answers, or one the test installs and starts (and stops).
class Engine {
 public:
  Engine() {
    if (docker({"info"}) == 0) {
      ok_ = true;
      return;
    }
    std::string out;
    const std::vector<std::string> need = {"docker.io", "docker-compose", "debootstrap"};
    std::vector<std::string> missing;
    for (const std::string& p : need) {
      if (test::runCommand({"dpkg-query", "-W", "-f=${Status}", p}, &out) != 0 ||
          out.find("install ok installed") == std::string::npos) {
        missing.push_back(p);
      }
    }
    if (!missing.empty()) {
      std::vector<std::string> apt = {"apt-get", "install", "-y", "-qq", "--no-install-recommends"};
      apt.insert(apt.end(), missing.begin(), missing.end());
      const std::map<std::string, std::string> env = {{"DEBIAN_FRONTEND", "noninteractive"}};
      if (test::runCommand({"apt-get", "update", "-qq"}, &out, 300.0, env) != 0 ||
          test::runCommand(apt, &out, 600.0, env) != 0) {
        error_ = "could not install the engine: " + out;
        return;
      }
      if (docker({"info"}) == 0) {  // the package's init script started the system's daemon: use that one
        ok_ = true;
        return;
      }
    }
    root_ = test::makeTempDir("skyswarm-dockerd");
    ChildProcess::Options o;
    o.stdout_file = root_ + "/dockerd.log";
    // Its own data and exec roots: everything it stores goes with the folder. iptables stays on (the default).
    daemon_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{"/usr/sbin/dockerd", "--data-root", root_ + "/data", "--exec-root", root_ + "/exec",
                                 "--pidfile", root_ + "/dockerd.pid"},
        o);
    for (int i = 0; i < 120 && !ok_; ++i) {
      if (daemon_->poll()) break;
      ok_ = docker({"info"}) == 0;
      if (!ok_) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    if (!ok_) error_ = "dockerd did not come up: " + test::slurp(root_ + "/dockerd.log");
  }
  ~Engine() {
    if (daemon_ != nullptr) {
      daemon_->stop(std::chrono::seconds(20));
      std::string out;
      // The default bridge the daemon made; its iptables chains stay, as after any dockerd.
      test::runCommand({"ip", "link", "delete", "docker0"}, &out);
      fs::remove_all(root_);
    }
  }
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  int docker(const std::vector<std::string>& args, std::string* out = nullptr, double timeout_s = 60.0) const {
    std::vector<std::string> cmd = {"docker"};
    cmd.insert(cmd.end(), args.begin(), args.end());
    std::string ignored;
    try {
      return test::runCommand(cmd, out != nullptr ? out : &ignored, timeout_s);
    } catch (const std::exception& e) {  // no docker CLI on this machine (yet)
      if (out != nullptr) *out = e.what();
      return -1;
    }
  }
  std::set<std::string> images() const {
    std::string out;
    docker({"images", "--all", "--quiet", "--no-trunc"}, &out);
    return lines(out);
  }

 private:
  bool ok_ = false;
  std::string error_;
  std::string root_;
  std::unique_ptr<ChildProcess> daemon_;
};

// False inside a chroot into a plain folder: no mount of this process's mount table sits at "/" (the mount
// that holds the folder is mounted outside it, so it is not listed).
bool rootIsAMountPoint() {
  std::istringstream in(test::slurp("/proc/self/mountinfo"));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string id, parent, device, root, mount_point;
    if (fields >> id >> parent >> device >> root >> mount_point && mount_point == "/") return true;
  }
  return false;
}

TEST(Docker, ComposeFliesTheDefaultMissionInContainersOnAnInternalNetwork) {
  ASSERT_EQ(geteuid(), 0u) << "the docker label needs root (CI runs as root): it installs and starts the engine";
  if (!rootIsAMountPoint()) {
    // A chroot: dockerd refuses to start without the cgroup hierarchies ("Devices cgroup isn't mounted"), which
    // a chroot's fresh /sys does not have, and runc needs a root it can pivot_root from. A machine or a VM runs it.
    GTEST_SKIP() << "inside a chroot (/ is not a mount point): a Docker engine can not run here";
  }
  Engine engine;
  ASSERT_TRUE(engine.ok()) << engine.error();
  const std::set<std::string> images_before = engine.images();
  const std::string base = "debian:bookworm";
  std::string out;
  if (engine.docker({"image", "inspect", base}) != 0) {
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_EQ(test::runCommand({kSource + "/deploy/make-base-image", base}, &out, 900.0), 0) << out;
    std::printf("base image made in %.0f s\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }

  const std::string dir = test::makeTempDir("skyswarm-docker");
  const std::string project = "skyswarm-test-" + std::to_string(getpid());
  const std::string image = project + ":latest";
  const std::string file = dir + "/compose.yaml";
  ASSERT_EQ(test::runCommand({kSource + "/deploy/make-compose", "forest-3", file, dir + "/out"}, &out, 30.0,
                             composeEnv(image)),
            0)
      << out;
  const std::vector<std::string> compose = {"docker-compose", "--project-name", project, "--file", file};
  auto composeRun = [&](std::vector<std::string> args, double timeout_s) {
    std::vector<std::string> cmd = compose;
    cmd.insert(cmd.end(), args.begin(), args.end());
    const auto t0 = std::chrono::steady_clock::now();
    const int status = test::runCommand(cmd, &out, timeout_s);
    std::printf("docker-compose %s: exit %d in %.0f s\n", args.front().c_str(), status,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return status;
  };

  const int built = composeRun({"build"}, 2400.0);
  const std::string build_log = out;
  std::string size;
  engine.docker({"image", "inspect", "-f", "{{.Size}}", image}, &size);
  std::printf("image %s: %.0f MB\n", image.c_str(), std::atof(size.c_str()) / 1e6);
  int up = -1;
  std::string up_log, network;
  if (built == 0) {
    up = composeRun({"up", "--no-build", "--exit-code-from", "world"}, 900.0);
    up_log = out;
    engine.docker({"network", "inspect", "-f", "{{.Internal}}", project + "_swarm"}, &network);
  }
  // The same swarm under DDS Security (make-compose --secure: credentials mounted, discovery by named peers).
  const std::string secure_file = dir + "/compose-secure.yaml";
  const std::vector<std::string> secure_compose = {"docker-compose", "--project-name", project + "-secure", "--file",
                                                   secure_file};
  int secure_up = -1;
  std::string secure_log;
  if (built == 0) {
    EXPECT_EQ(test::runCommand({kSource + "/deploy/make-compose", "--secure", dir + "/certs", "forest-3", secure_file,
                                dir + "/out-secure"},
                               &out, 60.0, composeEnv(image)),
              0)
        << out;
    std::vector<std::string> cmd = secure_compose;
    cmd.insert(cmd.end(), {"up", "--no-build", "--exit-code-from", "world"});
    const auto t0 = std::chrono::steady_clock::now();
    secure_up = test::runCommand(cmd, &secure_log, 900.0);
    std::printf("docker-compose up (secure): exit %d in %.0f s\n", secure_up,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cmd = secure_compose;
    cmd.insert(cmd.end(), {"down", "--volumes", "--remove-orphans"});
    test::runCommand(cmd, &out, 300.0);
  }
  // Everything the test made goes, whatever happened above.
  composeRun({"down", "--volumes", "--remove-orphans", "--rmi", "all"}, 300.0);
  for (int pass = 0; pass < 5; ++pass) {  // an image goes only after its children: leaves first, then parents
    for (const std::string& id : engine.images()) {
      if (!images_before.count(id)) engine.docker({"rmi", "--force", id});
    }
  }
  std::string left;
  engine.docker({"ps", "--all", "--quiet", "--filter", "name=" + project}, &left);
  EXPECT_TRUE(lines(left).empty()) << "containers left: " << left;
  engine.docker({"network", "ls", "--quiet", "--filter", "name=" + project}, &left);
  EXPECT_TRUE(lines(left).empty()) << "networks left: " << left;
  EXPECT_EQ(engine.images(), images_before) << "images left";

  ASSERT_EQ(built, 0) << build_log.substr(build_log.size() > 6000 ? build_log.size() - 6000 : 0);
  EXPECT_EQ(network, "true\n") << "the compose network is not internal";
  const std::string report = test::slurp(dir + "/out/report.json");
  ASSERT_FALSE(report.empty()) << up_log.substr(up_log.size() > 8000 ? up_log.size() - 8000 : 0);
  const nlohmann::json r = nlohmann::json::parse(report);
  EXPECT_EQ(up, 0) << up_log.substr(up_log.size() > 8000 ? up_log.size() - 8000 : 0);
  test::expectSafeSuccess(r);
  EXPECT_EQ(r["agents"].size(), 3u);
  for (int k = 1; k <= 3; ++k) {  // each agent container wrote its map into the shared output folder
    EXPECT_TRUE(fs::exists(dir + "/out/map3d-agent-" + std::to_string(k) + ".bt")) << k;
  }
  std::printf("mission in containers: %s, %.1f s sim in %.1f s wall, min separation %.2f m\n",
              r.value("success", false) ? "SUCCESS" : "FAILED", r.value("sim_time_s", 0.0), r.value("wall_time_s", 0.0),
              r["min_separation_m"].is_number() ? r["min_separation_m"].get<double>() : -1.0);

  const std::string secure_report = test::slurp(dir + "/out-secure/report.json");
  ASSERT_FALSE(secure_report.empty()) << secure_log.substr(secure_log.size() > 8000 ? secure_log.size() - 8000 : 0);
  const nlohmann::json sr = nlohmann::json::parse(secure_report);
  EXPECT_EQ(secure_up, 0) << secure_log.substr(secure_log.size() > 8000 ? secure_log.size() - 8000 : 0);
  test::expectSafeSuccess(sr);
  EXPECT_EQ(sr["secure"], true);
  EXPECT_EQ(test::slurp(dir + "/out-secure/ground_truth.csv"), test::slurp(dir + "/out/ground_truth.csv"))
      << "the secure mission flew differently";
  std::printf("secure mission in containers: %s, %.1f s wall\n", sr.value("success", false) ? "SUCCESS" : "FAILED",
              sr.value("wall_time_s", 0.0));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace swarm
