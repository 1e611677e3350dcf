// swarm-launch SCENARIO: the whole mission on this host. Validates the scenario (exit 2 before anything
// starts), starts one swarm-world and one swarm-agent per vehicle on a DDS domain of their own with the
// participant profile asked for (--qos-profile, default localhost), shows progress, stops every process it started on
// exit or Ctrl-C (by pid; the children also get SIGTERM from the kernel should the launcher die), cleans shared memory,
// plots, prints a summary, and exits like the world: 0 success, 1 mission failed, 2 bad input or a process that could
// not start. With --view it starts swarm-view first (the live view) and prints where to point a browser.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <thread>

#include "agent/mission/reference_file.hpp"
#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/dds/convert.hpp"
#include "common/dds/options.hpp"
#include "common/dds/security.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/shm_ports.hpp"
#include "common/log/log.hpp"
#include "common/scenario/scenario.hpp"

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

using WallClock = std::chrono::steady_clock;

std::string fmtOr(const nlohmann::json& j, const char* format, const char* none = "-") {
  if (j.is_null()) return none;
  char buf[64];
  std::snprintf(buf, sizeof buf, format, j.get<double>());
  return buf;
}

std::string lastLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

void printSummary(const nlohmann::json& r, const std::string& out_dir) {
  std::printf("\n%s: %s  (%s clock%s, %.1f s sim in %.1f s wall; %s)\n", r.value("scenario", "?").c_str(),
              r.value("success", false) ? "SUCCESS" : "FAILED", r.value("clock", "?").c_str(),
              r.value("secure", false) ? ", DDS Security" : "", r.value("sim_time_s", 0.0), r.value("wall_time_s", 0.0),
              r.value("end_reason", "").c_str());
  std::printf("collisions: obstacle %d, inter-agent %d;  min separation %s m;  SPL %s\n",
              r["collisions"].value("obstacle", 0), r["collisions"].value("inter_agent", 0),
              fmtOr(r["min_separation_m"], "%.2f").c_str(), fmtOr(r["spl"], "%.2f").c_str());
  std::printf("%5s %7s %9s %9s %9s %6s %10s %9s %10s  %s\n", "agent", "goal", "time [s]", "path [m]", "short [m]",
              "eff.", "mean [m/s]", "max [m/s]", "clear. [m]", "final state");
  for (const auto& a : r["agents"]) {
    std::printf("%5d %7s %9s %9s %9s %6s %10s %9s %10s  %s\n", a.value("id", 0),
                a.value("reached_goal", false) ? "yes" : "NO", fmtOr(a["time_to_goal_s"], "%.1f").c_str(),
                fmtOr(a["path_length_m"], "%.1f").c_str(), fmtOr(a["shortest_path_m"], "%.1f").c_str(),
                fmtOr(a["path_efficiency"], "%.2f").c_str(), fmtOr(a["mean_speed_mps"], "%.2f").c_str(),
                fmtOr(a["max_speed_mps"], "%.2f").c_str(), fmtOr(a["min_obstacle_clearance_m"], "%.2f").c_str(),
                a.value("final_state", "?").c_str());
  }
  const auto& p = r["planning"];
  std::printf("planning: front end %s ms median (%d runs), back end %s ms median (%d runs)\n",
              fmtOr(p["frontend_ms"]["median"], "%.2f").c_str(), p["frontend_ms"].value("count", 0),
              fmtOr(p["backend_ms"]["median"], "%.2f").c_str(), p["backend_ms"].value("count", 0));
  std::printf(
      "output: %s/ (report.json, ground_truth.csv, world.json, trajectories.png, map3d-agent-K.bt, grid2d-agent-K.png, "
      "logs/)\n",
      out_dir.c_str());
}

// The swarm credentials for `sc` in `dir`: made with make-certs (logged in `log`) when `dir` is missing or
// empty, else checked to hold an identity for every process of the mission. Throws std::invalid_argument.
void prepareCredentials(const std::string& dir, const swarm::Scenario& sc, const std::string& log) {
  std::error_code ec;
  if (!fs::exists(dir, ec) || fs::is_empty(dir, ec)) {
    std::vector<std::string> cmd = {"bash", swarm::shareDir() + "/make-certs", dir};
    for (const std::uint32_t id : sc.agentIds()) cmd.push_back(std::to_string(id));
    swarm::ChildProcess::Options o;
    o.stdout_file = log;
    swarm::ChildProcess make(cmd, o);
    const auto status = make.wait(std::chrono::minutes(5));
    if (status != 0) {
      throw std::invalid_argument("--secure " + dir + ": could not make the credentials (see " + log + ")");
    }
    spdlog::info("made the swarm's credentials for {} agents in {}", sc.agents.size(), dir);
    return;
  }
  std::vector<std::string> names = {swarm::dds::kWorldIdentity, swarm::dds::kLauncherIdentity};
  for (const std::uint32_t id : sc.agentIds()) names.push_back(swarm::dds::agentIdentity(id));
  for (const std::string& name : names) {
    if (!fs::exists(dir + "/" + name + "/identity.pem", ec)) {
      throw std::invalid_argument("--secure " + dir + ": no credentials for '" + name +
                                  "' (made for another scenario? use an empty or new folder to make them)");
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("swarm-launch: run a skyswarm mission on this host (one world, one agent process per vehicle)");
  std::string scenario_file, out_dir, clock = "lockstep", references, log_level = "info";
  double realtime_factor = 1.0, timeout = 0.0;
  std::optional<int> domain;
  bool no_plot = false;
  app.add_option("scenario", scenario_file, "scenario YAML file, or a shipped scenario by name (forest-3)")->required();
  app.add_option("--out", out_dir, "output folder (default out/<scenario name>)");
  app.add_option("--clock", clock, "lockstep (default) or realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--realtime-factor", realtime_factor, "realtime mode: sim seconds per wall second")
      ->check(CLI::Range(0.01, 1000.0));
  app.add_option("--domain", domain, "DDS domain id (default: a free one in [1, 99])")->check(CLI::Range(0, 232));
  std::string qos_profile, qos_file;
  app.add_option("--qos-profile", qos_profile,
                 "participant QoS profile for every process: localhost (default), localhost-udp (no shared memory) "
                 "or network (default: SWARM_QOS_PROFILE or localhost)");
  app.add_option("--qos-file", qos_file, "Fast DDS XML profile file (default: SWARM_QOS_FILE or the built-in one)");
  std::string net_interface, discovery_server;
  app.add_option("--interface", net_interface,
                 "with --qos-profile network: UDP only on this interface (name or IPv4 address), passed on");
  app.add_option("--discovery-server", discovery_server, "HOST:PORT of a discovery server, passed on");
  app.add_option("--timeout", timeout, "mission timeout [s of sim time] (default: the scenario's)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--references", references,
                 "fly given trajectories: DIR/agent-<id>.json per agent (agent/mission/reference_file.hpp)");
  std::string command = "auto";
  app.add_option("--command", command,
                 "what every agent commands: auto (rotor speeds in lockstep, setpoints in realtime; the default), "
                 "rotor-speeds or setpoints (swarm-agent --command)")
      ->check(CLI::IsMember({"auto", "rotor-speeds", "setpoints"}));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
  app.add_flag("--no-plot", no_plot, "do not draw trajectories.png");
  bool view = false;
  int view_port = 8765;
  std::string view_bind = "127.0.0.1";
  app.add_flag("--view", view,
               "watch the mission live: start swarm-view with it and print the page's URL (Foxglove and Lichtblick "
               "connect to the same port)");
  app.add_option("--view-port", view_port, "with --view: the page's and the Foxglove protocol's port")
      ->check(CLI::Range(0, 65535));
  app.add_option("--view-bind", view_bind, "with --view: the address it listens on (127.0.0.1: this machine only)");
  bool record = false;
  app.add_flag("--record", record,
               "record every topic to OUT/recording.mcap (swarm-spy record, with the scenario attached): open it in "
               "Foxglove or Lichtblick, or play it back");
  std::string secure;
  app.add_option("--secure", secure,
                 "DDS Security with the swarm credentials in DIR, made there for the scenario if DIR is missing or "
                 "empty (default: SWARM_SECURITY_DIR)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  swarm::log::init("swarm-launch", log_level);
  // A lockstep mission runs as fast as the host can (forest-3: 48 s of flight in 7 s): to be watched, a mission
  // with --view flies in realtime unless --clock says otherwise.
  if (view && app.count("--clock") == 0) {
    clock = "realtime";
    spdlog::info("--view: the mission flies in realtime, to be watched (--clock lockstep: as fast as it can)");
  }

  // Everything that can be checked is checked before any process starts.
  swarm::Scenario sc;
  try {
    scenario_file = swarm::resolveScenario(scenario_file);
    sc = swarm::loadScenarioFile(scenario_file);
    if (!references.empty()) {
      for (const swarm::AgentSpec& a : sc.agents) {
        swarm::agent::loadReferenceFile(references + "/agent-" + std::to_string(a.id) + ".json");
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  if (out_dir.empty()) out_dir = "out/" + sc.name;
  const std::string bin = swarm::executableDir();
  std::vector<std::string> exes = {"swarm-world", "swarm-agent"};
  if (view) exes.push_back("swarm-view");
  if (record) exes.push_back("swarm-spy");
  for (const std::string& exe : exes) {
    if (access((bin + "/" + exe).c_str(), X_OK) != 0) {
      spdlog::error("{}/{} is missing: build the project first", bin, exe);
      return 1;
    }
  }
  std::error_code ec;
  fs::create_directories(out_dir + "/logs", ec);
  if (ec) {
    spdlog::error("--out {}: cannot create it: {}", out_dir, ec.message());
    return 2;
  }
  fs::remove(out_dir + "/report.json", ec);
  // The processes append to their logs: a previous run's lines in the same folder would read as this run's.
  for (const auto& entry : fs::directory_iterator(out_dir + "/logs", ec)) {
    if (entry.path().extension() == ".log") fs::remove(entry.path(), ec);
  }
  swarm::dds::DdsOptions dds;
  try {
    dds.resolve(domain ? domain : std::optional<int>(swarm::dds::claimFreeDomain(1, 99)), qos_profile, qos_file);
    dds.resolveNetwork(net_interface, discovery_server);
    swarm::dds::checkParticipantProfile(dds);
    if (secure.empty() && std::getenv("SWARM_SECURITY_DIR") != nullptr) secure = std::getenv("SWARM_SECURITY_DIR");
    if (!secure.empty()) {
      if (!dds.discovery_server.empty()) {
        throw std::invalid_argument("--secure with --discovery-server: Fast DDS 2.9's discovery server has no DDS "
                                    "Security; use multicast discovery (--interface)");
      }
      prepareCredentials(secure, sc, out_dir + "/logs/make-certs.log");
      dds.resolveSecurity(secure);
      const swarm::dds::Credentials mine = swarm::dds::credentialsIn(dds.security_dir, swarm::dds::kLauncherIdentity);
      swarm::dds::checkCredentials(mine);  // the others are each process's own to check
    }
  } catch (const std::invalid_argument& e) {  // a bad flag: exit 2 is bad input only
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {  // e.g. no free domain
    spdlog::error("{}", e.what());
    return 1;
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGHUP, onSignal);
  const auto wall_start = WallClock::now();
  std::vector<std::string> common = {
      "--domain", std::to_string(dds.domain), "--qos-profile", dds.profile, "--qos-file", dds.qos_file, "--log-level",
      log_level};
  if (!dds.interface_address.empty()) common.insert(common.end(), {"--interface", dds.interface_address});
  if (!dds.discovery_server.empty()) common.insert(common.end(), {"--discovery-server", dds.discovery_server});
  if (dds.secure()) common.insert(common.end(), {"--secure", dds.security_dir});
  std::map<std::string, std::string> env = {{"SWARM_LAUNCHER_PID", std::to_string(getpid())}};
  std::vector<std::string> world_cmd = {bin + "/swarm-world",
                                        "--scenario",
                                        scenario_file,
                                        "--out",
                                        out_dir,
                                        "--clock",
                                        clock,
                                        "--realtime-factor",
                                        std::to_string(realtime_factor)};
  if (timeout > 0) world_cmd.insert(world_cmd.end(), {"--timeout", std::to_string(timeout)});
  world_cmd.insert(world_cmd.end(), common.begin(), common.end());

  // A watcher's command: no shared memory, so nothing is left behind should it be killed.
  // (swarm-spy has no log: no --log-level for it)
  const auto watcher = [&](std::vector<std::string> cmd) {
    const bool logs = cmd[0] != bin + "/swarm-spy";
    for (std::size_t i = 0; i < common.size(); ++i) {
      if (!logs && common[i] == "--log-level") {
        ++i;
        continue;
      }
      cmd.push_back(common[i] == "localhost" && i > 0 && common[i - 1] == "--qos-profile" ? "localhost-udp" : common[i]);
    }
    return cmd;
  };
  // The recorder and the live view first, so that they see the whole mission (a lockstep one takes no time to
  // start). Each says on stdout when it is ready.
  const auto startWatcher = [&](const std::vector<std::string>& cmd, const std::string& ready) {
    swarm::ChildProcess::Options o;
    o.env = env;
    o.capture_stdout = true;
    std::pair<std::unique_ptr<swarm::ChildProcess>, std::string> started;
    try {
      started.first = std::make_unique<swarm::ChildProcess>(cmd, o);
      while (auto line = started.first->readLine(std::chrono::seconds(10))) {
        if (line->rfind(ready, 0) == 0) {
          started.second = line->substr(ready.size());
          break;
        }
      }
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
    }
    return started;
  };
  std::unique_ptr<swarm::ChildProcess> recorder;
  if (record) {
    // What the agents need to be replayed from it (swarm-agent --replay): the scenario, and how they were run.
    auto [process, line] = startWatcher(watcher({bin + "/swarm-spy", "record", "--out", out_dir + "/recording.mcap",
                                                 "--scenario", scenario_file, "--meta", "clock=" + clock, "--meta",
                                                 "command=" + command, "--meta", "references=" + references}),
                                        "swarm-spy: recording ");
    if (line.empty()) {
      spdlog::error("--record: swarm-spy record did not start (its messages are above); no mission was started");
      return 1;
    }
    recorder = std::move(process);
    spdlog::info("recording to {}/recording.mcap", out_dir);
  }
  std::unique_ptr<swarm::ChildProcess> viewer;
  if (view) {
    // Its one line on stdout says where it serves; its log goes to stderr.
    auto [process, url] = startWatcher(
        watcher({bin + "/swarm-view", "--port", std::to_string(view_port), "--bind", view_bind}), "swarm-view: ");
    if (url.empty()) {
      spdlog::error("--view: swarm-view did not start (its messages are above); no mission was started");
      return 1;
    }
    viewer = std::move(process);
    spdlog::info("live view: {}", url);
  }

  std::unique_ptr<swarm::ChildProcess> world;
  std::vector<std::unique_ptr<swarm::ChildProcess>> agents;
  try {
    swarm::ChildProcess::Options wo;
    wo.env = env;
    wo.stdout_file = out_dir + "/logs/world.log";
    world = std::make_unique<swarm::ChildProcess>(world_cmd, wo);
    for (const swarm::AgentSpec& a : sc.agents) {
      std::vector<std::string> cmd = {
          bin + "/swarm-agent", "--scenario", scenario_file, "--id", std::to_string(a.id), "--out", out_dir,
          "--command",          command};
      if (!references.empty()) {
        cmd.insert(cmd.end(), {"--reference", references + "/agent-" + std::to_string(a.id) + ".json"});
      }
      cmd.insert(cmd.end(), common.begin(), common.end());
      swarm::ChildProcess::Options ao;
      ao.env = env;
      ao.stdout_file = out_dir + "/logs/agent-" + std::to_string(a.id) + ".log";
      agents.push_back(std::make_unique<swarm::ChildProcess>(cmd, ao));
    }
  } catch (const std::exception& e) {  // a process could not be started: not the input's fault
    spdlog::error("{}", e.what());
    return 1;
  }
  spdlog::info("mission '{}': world pid {} and {} agents on DDS domain {}; logs in {}/logs", sc.name, world->pid(),
               agents.size(), dds.domain, out_dir);

  // Progress from the world's own topics.
  std::unique_ptr<swarm::dds::Participant> participant;
  std::unique_ptr<swarm::dds::Reader<swarm::Clock>> clock_reader;
  std::unique_ptr<swarm::dds::Reader<swarm::FleetTruth>> fleet;  // every vehicle, 20 Hz: not 100 Hz per vehicle
  try {
    swarm::dds::DdsOptions watch = dds.forAgents(sc.agentIds());
    // No shared memory for the watcher: nothing is left behind should the launcher be killed.
    if (watch.profile == "localhost") watch.profile = "localhost-udp";
    participant = std::make_unique<swarm::dds::Participant>(watch.as(swarm::dds::kLauncherIdentity), "swarm-launch");
    clock_reader = std::make_unique<swarm::dds::Reader<swarm::Clock>>(*participant);
    fleet = std::make_unique<swarm::dds::Reader<swarm::FleetTruth>>(*participant);
  } catch (const std::exception& e) {
    spdlog::warn("no progress display: {}", e.what());
  }
  const bool tty = isatty(STDOUT_FILENO) != 0;
  int exit_code = 2;
  bool aborted = false;
  auto last_print = WallClock::now() - std::chrono::seconds(10);
  std::vector<bool> reported(agents.size(), false);
  while (true) {
    if (const auto status = world->poll()) {
      exit_code = *status;
      break;
    }
    if (g_stop) {
      aborted = true;  // exit 1 (mission failed) unless something could not start
      spdlog::warn("interrupted: stopping the mission");
      world->stop(std::chrono::seconds(10));  // SIGTERM: the world still writes its report
      exit_code = 1;
      break;
    }
    bool could_not_start = false;
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const auto s = agents[i]->poll();
      if (!s || *s == 0 || *s == 128 + SIGTERM || reported[i]) continue;
      reported[i] = true;
      spdlog::error("agent {} exited with status {}: {} (see {}/logs/agent-{}.log)", sc.agents[i].id, *s,
                    lastLine(out_dir + "/logs/agent-" + std::to_string(sc.agents[i].id) + ".log"), out_dir,
                    sc.agents[i].id);
      could_not_start = could_not_start || *s == 2;
    }
    if (could_not_start) {  // bad input to an agent: the mission cannot happen
      world->stop(std::chrono::seconds(10));
      exit_code = 2;
      aborted = true;
      break;
    }
    const auto now = WallClock::now();
    if (clock_reader && now - last_print >= std::chrono::milliseconds(tty ? 500 : 5000)) {
      last_print = now;
      if (const auto c = clock_reader->latest(0)) {
        std::set<std::uint32_t> at_goal;  // of the scenario's ids (a NaN position is never within the tolerance)
        if (const auto f = fleet->latest(0)) {
          for (const swarm::GroundTruth& g : f->vehicles()) {
            const swarm::AgentSpec* a = sc.findAgent(g.agent_id());
            if (a != nullptr && (swarm::dds::toEigen(g.position()) - a->goal).norm() <= sc.mission.goal_tolerance_m) {
              at_goal.insert(a->id);
            }
          }
        }
        const double wall = std::chrono::duration<double>(now - wall_start).count();
        std::printf("%st=%6.1f s  at goal %zu/%zu  real-time factor %5.1fx  [%s]%s", tty ? "\r" : "",
                    c->header().stamp(), at_goal.size(), sc.agents.size(), wall > 0 ? c->header().stamp() / wall : 0.0,
                    c->phase() == swarm::PHASE_WAITING ? "waiting for agents" : clock.c_str(), tty ? "   " : "\n");
        std::fflush(stdout);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (tty) std::printf("\n");
  // The agents leave on the world's end-of-mission clock; whoever does not is stopped.
  for (auto& a : agents) {
    if (!a->wait(std::chrono::seconds(aborted ? 2 : 10))) a->stop();
  }
  if (viewer) viewer->stop();
  if (recorder) recorder->stop(std::chrono::seconds(30));  // SIGTERM: it writes the file's summary and exits
  clock_reader.reset();
  fleet.reset();
  participant.reset();
  // What processes that died abruptly left in shared memory (common/dds/shm_ports.hpp).
  const swarm::dds::ShmRemoved orphans = swarm::dds::removeOrphanedShm(dds.domain);
  if (orphans.ports + orphans.segments > 0) {
    spdlog::debug("removed {} orphaned shared-memory ports of domain {} and {} segments", orphans.ports, dds.domain,
                  orphans.segments);
  }

  std::ifstream in(out_dir + "/report.json");
  if (!in) {
    spdlog::error("the world wrote no report (exit status {}); see {}/logs/world.log", exit_code, out_dir);
    return exit_code == 0 ? 1 : exit_code;
  }
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    spdlog::error("{}/report.json: {}", out_dir, e.what());
    return 1;
  }
  if (!no_plot) {
    const std::string script = swarm::shareDir() + "/plot_mission.py";
    swarm::ChildProcess::Options o;
    o.stdout_file = out_dir + "/logs/plot.log";
    o.env = {{"MPLBACKEND", "Agg"}};
    try {
      swarm::ChildProcess plot({"/usr/bin/python3", script, out_dir}, o);
      const auto s = plot.wait(std::chrono::seconds(60));
      if (!s || *s != 0) spdlog::warn("no trajectories.png (see {}/logs/plot.log)", out_dir);
    } catch (const std::exception& e) {
      spdlog::warn("no trajectories.png: {}", e.what());
    }
  }
  printSummary(report, out_dir);
  return aborted ? std::max(exit_code, 1) : exit_code;
}
