#pragma once
// Runs swarm-world with one agent process per vehicle on a private DDS domain and collects what the world
// wrote: its exit status, report.json and ground_truth.csv. Every process it starts is stopped by pid.

#include <nlohmann/json.hpp>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/core/process.hpp"

namespace swarm::test {

struct MissionRun {
  int world_exit = -1;
  std::vector<int> agent_exits;
  nlohmann::json report;
  std::string ground_truth_csv;
  std::string out_dir;
  std::string world_log;
};

struct MissionSetup {
  std::string scenario;                 // path
  std::vector<std::string> world_args;  // e.g. {"--clock", "realtime"}
  std::string agent_binary = "swarm_scripted_agent";
  // Extra arguments per agent id (1-based index into the scenario's agent list order).
  std::vector<std::vector<std::string>> agent_args;
  int agents = 0;                 // how many agent processes (ids 1..agents)
  std::vector<int> start_order;   // the ids in the order their processes start (default 1..agents; startAgent
                                  // starts one left out)
  double start_interval_s = 0.0;  // wall time between two agent starts
  double wall_timeout_s = 240.0;
  std::string qos_file;                       // the Fast DDS profile file (default: the shipped one)
  std::map<int, std::string> agent_qos_files;  // instead of qos_file, by agent id
  int domain = -1;  // the DDS domain (claimDomain()'s, when < 0): a watcher started first can name it
};

MissionRun runMission(const MissionSetup& setup);

// The same in two steps, for tests that act on the processes while the mission flies (signals, tools).
struct RunningMission {
  int domain = 0;
  std::string out_dir;
  std::unique_ptr<ChildProcess> world;
  std::map<int, std::unique_ptr<ChildProcess>> agents;  // by agent id
  std::map<int, std::vector<std::string>> agent_commands;  // by agent id, to restart one
  std::vector<std::string> world_command;
  double wall_timeout_s = 240.0;
};
RunningMission startMission(const MissionSetup& setup);
MissionRun finishMission(RunningMission& mission);
// Starts agent `id` (one that setup.start_order left out).
void startAgent(RunningMission& mission, int id);
// Starts agent `id` again with the same command line (same id, a new process), after its process has ended
// (it was killed); its log goes on in the same file. Returns the old process's exit status.
int restartAgent(RunningMission& mission, int id);
// The same for the world, with `extra` arguments (such as --resume); its log goes on in world.log.
int restartWorld(RunningMission& mission, const std::vector<std::string>& extra);
// The sim time of the newest complete row the world has written to ground_truth.csv (0 before any).
double simTimeOf(const RunningMission& mission);
// Waits until the mission's sim time reaches `t`; false after `timeout_s` of wall time.
bool waitForSimTime(const RunningMission& mission, double t, double timeout_s = 120.0);

// swarm-launch on a scenario with the test's own DDS domain (claimDomain, or `domain` when >= 0) and a fresh
// output folder.
struct Launch {
  int exit = -1;
  nlohmann::json report;
  std::string out;     // the output folder
  std::string output;  // the launcher's stdout and stderr
};
Launch runLaunch(const std::string& scenario, const std::vector<std::string>& extra, double wall_timeout_s = 240.0,
                 int domain = -1);

// The whole file ("" when it can not be read).
std::string slurp(const std::string& path);

// Runs a command to its end (stopped after `timeout_s`) with `env` added; returns its exit status and, in
// `output`, what it printed (stdout and stderr).
int runCommand(const std::vector<std::string>& cmd, std::string* output = nullptr, double timeout_s = 30.0,
               const std::map<std::string, std::string>& env = {});

// A fresh empty directory under /tmp, removed when the test process exits unless a test failed (or
// SKYSWARM_KEEP_TEST_OUTPUT is set).
std::string makeTempDir(const std::string& prefix);

// ground_truth.csv parsed: rows of (t, id, x, y, z).
struct GtRow {
  double t;
  unsigned id;
  double x, y, z;
};
std::vector<GtRow> parseGroundTruth(const std::string& csv);

}  // namespace swarm::test
