#include "tests/support/mission_runner.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/core/process.hpp"
#include "common/dds/shm_ports.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm::test {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int runCommand(const std::vector<std::string>& cmd, std::string* output, double timeout_s,
               const std::map<std::string, std::string>& env) {
  const std::string dir = makeTempDir("skyswarm-cmd");
  ChildProcess::Options o;
  o.stdout_file = dir + "/out.log";
  o.env = env;
  int status = -1;
  {
    ChildProcess p(cmd, o);
    const auto s = p.wait(std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000)));
    status = s ? *s : p.stop();
  }
  if (output != nullptr) *output = slurp(dir + "/out.log");
  std::filesystem::remove_all(dir);
  return status;
}

namespace {

std::vector<std::string>& tempDirs() {
  static std::vector<std::string> dirs;
  return dirs;
}

// At exit: a test that passed leaves nothing under /tmp; a failed one keeps its outputs to look at.
void removeTempDirs() {
  std::error_code ec;
  auto& dirs = tempDirs();
  dirs.erase(
      std::remove_if(dirs.begin(), dirs.end(), [&](const std::string& d) { return !std::filesystem::exists(d, ec); }),
      dirs.end());
  if (dirs.empty()) return;
  if (::testing::UnitTest::GetInstance()->Failed() || std::getenv("SKYSWARM_KEEP_TEST_OUTPUT") != nullptr) {
    std::fprintf(stderr, "test outputs kept in:");
    for (const std::string& d : tempDirs()) std::fprintf(stderr, " %s", d.c_str());
    std::fprintf(stderr, "\n");
    return;
  }
  for (const std::string& d : dirs) std::filesystem::remove_all(d, ec);
}

}  // namespace

std::string makeTempDir(const std::string& prefix) {
  std::string pattern = "/tmp/" + prefix + "-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  // The list outlives the handler: it was constructed before the handler was registered.
  static const bool registered = (tempDirs(), std::atexit(removeTempDirs) == 0);
  (void)registered;
  tempDirs().push_back(pattern);
  return pattern;
}

RunningMission startMission(const MissionSetup& setup) {
  RunningMission m;
  m.out_dir = makeTempDir("skyswarm-mission");
  m.domain = setup.domain >= 0 ? setup.domain : claimDomain();
  m.wall_timeout_s = setup.wall_timeout_s;
  const std::string domain = std::to_string(m.domain);
  const std::string qos =
      setup.qos_file.empty() ? std::string(SKYSWARM_SOURCE_DIR) + "/deploy/qos/skyswarm_qos.xml" : setup.qos_file;
  std::vector<std::string> world = {
      binPath("swarm-world"), "--scenario", setup.scenario, "--domain", domain, "--qos-profile", "localhost",
      "--qos-file",           qos,          "--out",        m.out_dir};
  world.insert(world.end(), setup.world_args.begin(), setup.world_args.end());
  ChildProcess::Options world_opts;
  world_opts.stdout_file = m.out_dir + "/world.log";
  m.world = std::make_unique<ChildProcess>(world, world_opts);
  m.world_command = world;
  for (int i = 1; i <= setup.agents; ++i) {
    std::vector<std::string> args = {binPath(setup.agent_binary),
                                     "--scenario",
                                     setup.scenario,
                                     "--id",
                                     std::to_string(i),
                                     "--domain",
                                     domain,
                                     "--qos-profile",
                                     "localhost",
                                     "--qos-file",
                                     setup.agent_qos_files.count(i) ? setup.agent_qos_files.at(i) : qos};
    if (static_cast<std::size_t>(i - 1) < setup.agent_args.size()) {
      const auto& extra = setup.agent_args[static_cast<std::size_t>(i - 1)];
      args.insert(args.end(), extra.begin(), extra.end());
    }
    m.agent_commands[i] = std::move(args);
  }
  std::vector<int> order = setup.start_order;
  if (order.empty()) {
    for (int i = 1; i <= setup.agents; ++i) order.push_back(i);
  }
  for (int i : order) {
    if (!m.agents.empty() && setup.start_interval_s > 0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(setup.start_interval_s));
    }
    startAgent(m, i);
  }
  return m;
}

void startAgent(RunningMission& m, int id) {
  ChildProcess::Options o;
  o.stdout_file = m.out_dir + "/agent" + std::to_string(id) + ".log";
  m.agents[id] = std::make_unique<ChildProcess>(m.agent_commands.at(id), o);
}

int restartWorld(RunningMission& m, const std::vector<std::string>& extra) {
  const auto old = m.world->wait(std::chrono::seconds(10));
  const int status = old ? *old : m.world->stop();
  std::vector<std::string> cmd = m.world_command;
  cmd.insert(cmd.end(), extra.begin(), extra.end());
  ChildProcess::Options o;
  o.stdout_file = m.out_dir + "/world.log";
  m.world = std::make_unique<ChildProcess>(cmd, o);
  return status;
}

int restartAgent(RunningMission& m, int id) {
  const auto old = m.agents.at(id)->wait(std::chrono::seconds(10));
  const int status = old ? *old : m.agents.at(id)->stop();
  startAgent(m, id);
  return status;
}

MissionRun finishMission(RunningMission& m) {
  MissionRun run;
  run.out_dir = m.out_dir;
  const auto timeout = std::chrono::milliseconds(static_cast<long>(m.wall_timeout_s * 1000));
  const auto status = m.world->wait(timeout);
  run.world_exit = status ? *status : m.world->stop();
  for (auto& [id, a] : m.agents) {
    const auto s = a->wait(std::chrono::seconds(10));
    run.agent_exits.push_back(s ? *s : a->stop());
  }
  // A killed process's shared-memory files would outlive the test (common/dds/shm_ports.hpp).
  dds::removeOrphanedShm(m.domain);
  run.world_log = slurp(m.out_dir + "/world.log");
  const std::string report = slurp(m.out_dir + "/report.json");
  if (!report.empty()) run.report = nlohmann::json::parse(report);
  run.ground_truth_csv = slurp(m.out_dir + "/ground_truth.csv");
  return run;
}

double simTimeOf(const RunningMission& m) {
  const std::string csv = slurp(m.out_dir + "/ground_truth.csv");
  const std::size_t end = csv.rfind('\n');
  if (end == std::string::npos || end == 0) return 0.0;
  const std::size_t begin = csv.rfind('\n', end - 1);
  const std::string row = csv.substr(begin == std::string::npos ? 0 : begin + 1, end);
  return std::isdigit(static_cast<unsigned char>(row[0])) ? std::stod(row) : 0.0;
}

bool waitForSimTime(const RunningMission& m, double t, double timeout_s) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (simTimeOf(m) < t) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

MissionRun runMission(const MissionSetup& setup) {
  RunningMission m = startMission(setup);
  return finishMission(m);
}

std::vector<GtRow> parseGroundTruth(const std::string& csv) {
  std::vector<GtRow> rows;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    GtRow r{};
    if (std::sscanf(line.c_str(), "%lf,%u,%lf,%lf,%lf", &r.t, &r.id, &r.x, &r.y, &r.z) == 5) rows.push_back(r);
  }
  return rows;
}

Launch runLaunch(const std::string& scenario, const std::vector<std::string>& extra, double wall_timeout_s,
                 int domain) {
  Launch l;
  l.out = makeTempDir("skyswarm-launch") + "/out";
  std::vector<std::string> cmd = {binPath("swarm-launch"),
                                  scenario,
                                  "--out",
                                  l.out,
                                  "--domain",
                                  std::to_string(domain >= 0 ? domain : claimDomain())};
  cmd.insert(cmd.end(), extra.begin(), extra.end());
  ChildProcess::Options o;
  o.stdout_file = l.out + ".log";
  ChildProcess p(cmd, o);
  const auto s =
      p.wait(std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(wall_timeout_s)));
  l.exit = s ? *s : p.stop();
  std::ifstream log(l.out + ".log");
  std::stringstream text;
  text << log.rdbuf();
  l.output = text.str();
  std::ifstream report(l.out + "/report.json");
  if (report) l.report = nlohmann::json::parse(report);
  return l;
}

}  // namespace swarm::test
