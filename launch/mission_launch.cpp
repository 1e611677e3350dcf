#include "launch/mission_launch.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/dds/convert.hpp"
#include "common/dds/options.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/security.hpp"
#include "common/dds/shm_ports.hpp"
#include "common/scenario/reference_file.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::launch {
namespace {

namespace fs = std::filesystem;
using WallClock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

// A reason to exit now, with the status to exit with (logged by launchMission).
struct Exit : std::runtime_error {
  Exit(int c, const std::string& why) : std::runtime_error(why), code(c) {}
  int code;
};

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
  if (r.value("clock", "") == "realtime") {
    std::printf("real time: %s x (sim / wall over the run); sim time slipped %s s; latest tick %s ms after its time\n",
                fmtOr(r["realtime_factor"], "%.3f").c_str(), fmtOr(r["sim_time_slipped_s"], "%.2f").c_str(),
                fmtOr(r["max_tick_lateness_ms"], "%.1f").c_str());
  }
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
void prepareCredentials(const std::string& dir, const Scenario& sc, const std::string& log) {
  std::error_code ec;
  if (!fs::exists(dir, ec) || fs::is_empty(dir, ec)) {
    std::vector<std::string> cmd = {"bash", shareDir() + "/make-certs", dir};
    for (const std::uint32_t id : sc.agentIds()) cmd.push_back(std::to_string(id));
    ChildProcess::Options o;
    o.stdout_file = log;
    ChildProcess make(cmd, o);
    const auto status = make.wait(std::chrono::minutes(5));
    if (status != 0) {
      throw std::invalid_argument("--secure " + dir + ": could not make the credentials (see " + log + ")");
    }
    spdlog::info("made the swarm's credentials for {} agents in {}", sc.agents.size(), dir);
    return;
  }
  std::vector<std::string> names = {dds::kWorldIdentity, dds::kLauncherIdentity};
  for (const std::uint32_t id : sc.agentIds()) names.push_back(dds::agentIdentity(id));
  for (const std::string& name : names) {
    if (!fs::exists(dir + "/" + name + "/identity.pem", ec)) {
      throw std::invalid_argument("--secure " + dir + ": no credentials for '" + name +
                                  "' (made for another scenario? use an empty or new folder to make them)");
    }
  }
}

// What the checks before any process starts found.
struct Prepared {
  Scenario sc;
  std::string scenario_file;  // resolved
  std::string out_dir;
  std::string bin;  // where the executables are
  dds::DdsOptions dds;
};

// The DDS options every process gets (a free domain unless one was asked for), checked; the credentials made
// or checked with --secure. Throws std::invalid_argument for a bad flag, anything else when e.g. no domain is free.
dds::DdsOptions prepareDds(LaunchOptions& o, const Scenario& sc, const std::string& out_dir) {
  dds::DdsOptions d;
  d.resolve(o.domain ? o.domain : std::optional<int>(dds::claimFreeDomain(1, 99)), o.qos_profile, o.qos_file);
  d.resolveNetwork(o.net_interface, o.discovery_server);
  dds::checkParticipantProfile(d);
  if (o.secure.empty() && std::getenv("SWARM_SECURITY_DIR") != nullptr) o.secure = std::getenv("SWARM_SECURITY_DIR");
  if (o.secure.empty()) return d;
  if (!d.discovery_server.empty()) {
    throw std::invalid_argument("--secure with --discovery-server: Fast DDS 2.9's discovery server has no DDS "
                                "Security; use multicast discovery (--interface)");
  }
  prepareCredentials(o.secure, sc, out_dir + "/logs/make-certs.log");
  d.resolveSecurity(o.secure);
  // The launcher's own credentials; the others are each process's own to check.
  dds::checkCredentials(dds::credentialsIn(d.security_dir, dds::kLauncherIdentity));
  return d;
}

// Everything that can be checked is checked before any process starts. Throws Exit.
Prepared prepare(LaunchOptions& o) {
  Prepared p;
  try {
    p.scenario_file = resolveScenario(o.scenario);
    p.sc = loadScenarioFile(p.scenario_file);
    if (!o.references.empty()) {
      for (const AgentSpec& a : p.sc.agents) loadReferenceFile(o.references + "/agent-" + std::to_string(a.id) + ".json");
    }
  } catch (const std::exception& e) {
    throw Exit(2, e.what());
  }
  p.out_dir = o.out_dir.empty() ? "out/" + p.sc.name : o.out_dir;
  p.bin = executableDir();
  std::vector<std::string> exes = {"swarm-world", "swarm-agent"};
  if (o.view) exes.push_back("swarm-view");
  if (o.record) exes.push_back("swarm-spy");
  for (const std::string& exe : exes) {
    if (access((p.bin + "/" + exe).c_str(), X_OK) != 0) throw Exit(1, p.bin + "/" + exe + " is missing: build the project first");
  }
  std::error_code ec;
  fs::create_directories(p.out_dir + "/logs", ec);
  if (ec) throw Exit(2, "--out " + p.out_dir + ": cannot create it: " + ec.message());
  fs::remove(p.out_dir + "/report.json", ec);
  fs::remove(p.out_dir + "/start_failure.json", ec);
  // The processes append to their logs: a previous run's lines in the same folder would read as this run's.
  for (const auto& entry : fs::directory_iterator(p.out_dir + "/logs", ec)) {
    if (entry.path().extension() == ".log") fs::remove(entry.path(), ec);
  }
  try {
    p.dds = prepareDds(o, p.sc, p.out_dir);
  } catch (const std::invalid_argument& e) {  // a bad flag: exit 2 is bad input only
    throw Exit(2, e.what());
  } catch (const std::exception& e) {  // e.g. no free domain
    throw Exit(1, e.what());
  }
  return p;
}

// The command lines of the mission's processes.
struct ProcessPlan {
  std::map<std::string, std::string> env;  // every process's
  std::vector<std::string> recorder, viewer;  // empty: not asked for
  std::vector<std::string> world;
  std::vector<std::vector<std::string>> agents;  // in scenario order
};

ProcessPlan planProcesses(const LaunchOptions& o, const Prepared& p) {
  ProcessPlan plan;
  plan.env = {{"SWARM_LAUNCHER_PID", std::to_string(getpid())}};
  const dds::DdsOptions& d = p.dds;
  std::vector<std::string> common = {
      "--domain", std::to_string(d.domain), "--qos-profile", d.profile, "--qos-file", d.qos_file, "--log-level",
      o.log_level};
  if (!d.interface_address.empty()) common.insert(common.end(), {"--interface", d.interface_address});
  if (!d.discovery_server.empty()) common.insert(common.end(), {"--discovery-server", d.discovery_server});
  if (d.secure()) common.insert(common.end(), {"--secure", d.security_dir});
  const auto with = [](std::vector<std::string> cmd, const std::vector<std::string>& more) {
    cmd.insert(cmd.end(), more.begin(), more.end());
    return cmd;
  };
  plan.world = {p.bin + "/swarm-world", "--scenario", p.scenario_file, "--out", p.out_dir, "--clock", o.clock,
                "--realtime-factor", std::to_string(o.realtime_factor)};
  if (o.timeout_s > 0) plan.world.insert(plan.world.end(), {"--timeout", std::to_string(o.timeout_s)});
  plan.world = with(plan.world, common);
  for (const AgentSpec& a : p.sc.agents) {
    std::vector<std::string> cmd = {p.bin + "/swarm-agent", "--scenario", p.scenario_file, "--id", std::to_string(a.id),
                                    "--out", p.out_dir, "--command", o.command};
    if (!o.references.empty()) {
      cmd.insert(cmd.end(), {"--reference", o.references + "/agent-" + std::to_string(a.id) + ".json"});
    }
    plan.agents.push_back(with(cmd, common));
  }
  // A watcher: no shared memory, so nothing is left behind should it be killed (and swarm-spy has no log, so
  // no --log-level).
  const auto watcher = [&](std::vector<std::string> cmd, bool logs) {
    for (std::size_t i = 0; i < common.size(); ++i) {
      if (!logs && common[i] == "--log-level") {
        ++i;
        continue;
      }
      cmd.push_back(common[i] == "localhost" && i > 0 && common[i - 1] == "--qos-profile" ? "localhost-udp" : common[i]);
    }
    return cmd;
  };
  if (o.record) {
    // What the agents need to be replayed from it (swarm-agent --replay): the scenario, and how they were run.
    plan.recorder = watcher({p.bin + "/swarm-spy", "record", "--out", p.out_dir + "/recording.mcap", "--scenario",
                             p.scenario_file, "--meta", "clock=" + o.clock, "--meta", "command=" + o.command, "--meta",
                             "references=" + o.references},
                            false);
  }
  if (o.view) {
    plan.viewer = watcher({p.bin + "/swarm-view", "--port", std::to_string(o.view_port), "--bind", o.view_bind}, true);
  }
  return plan;
}

// Progress from the world's own topics: the mission's time and how many vehicles are at their goal.
class ProgressDisplay {
 public:
  ProgressDisplay(const Prepared& p, const std::string& clock, WallClock::time_point wall_start)
      : sc_(p.sc), clock_name_(clock), wall_start_(wall_start), tty_(isatty(STDOUT_FILENO) != 0) {
    try {
      dds::DdsOptions watch = p.dds.forAgents(sc_.agentIds());
      // No shared memory for the watcher: nothing is left behind should the launcher be killed.
      if (watch.profile == "localhost") watch.profile = "localhost-udp";
      participant_ = std::make_unique<dds::Participant>(watch.as(dds::kLauncherIdentity), "swarm-launch");
      clock_ = std::make_unique<dds::Reader<Clock>>(*participant_);
      fleet_ = std::make_unique<dds::Reader<FleetTruth>>(*participant_);
    } catch (const std::exception& e) {
      spdlog::warn("no progress display: {}", e.what());
      clock_.reset();
    }
  }
  ~ProgressDisplay() {
    if (tty_) std::printf("\n");
  }

  // A line every 500 ms on a terminal (in place), every 5 s otherwise.
  void show(WallClock::time_point now) {
    if (!clock_ || now - last_print_ < std::chrono::milliseconds(tty_ ? 500 : 5000)) return;
    last_print_ = now;
    const auto c = clock_->latest(0);
    if (!c) return;
    std::set<std::uint32_t> at_goal;  // of the scenario's ids (a NaN position is never within the tolerance)
    if (const auto f = fleet_->latest(0)) {
      for (const GroundTruth& g : f->vehicles()) {
        const AgentSpec* a = sc_.findAgent(g.agent_id());
        if (a != nullptr && (dds::toEigen(g.position()) - a->goal).norm() <= sc_.mission.goal_tolerance_m) {
          at_goal.insert(a->id);
        }
      }
    }
    const double wall = std::chrono::duration<double>(now - wall_start_).count();
    std::printf("%st=%6.1f s  at goal %zu/%zu  real-time factor %5.1fx  [%s]%s", tty_ ? "\r" : "", c->header().stamp(),
                at_goal.size(), sc_.agents.size(), wall > 0 ? c->header().stamp() / wall : 0.0,
                c->phase() == PHASE_WAITING ? "waiting for agents" : clock_name_.c_str(), tty_ ? "   " : "\n");
    std::fflush(stdout);
  }

 private:
  const Scenario& sc_;
  const std::string clock_name_;
  const WallClock::time_point wall_start_;
  const bool tty_;
  WallClock::time_point last_print_ = WallClock::now() - std::chrono::seconds(10);
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<Clock>> clock_;
  std::unique_ptr<dds::Reader<FleetTruth>> fleet_;  // every vehicle, 20 Hz: not 100 Hz per vehicle
};

// How the mission's processes ended.
struct Outcome {
  int exit_code = 2;     // the world's, or the launcher's when it stopped the mission
  bool aborted = false;  // stopped by Ctrl-C or by an agent that could not start
};

// The processes of one mission. Whatever still runs when it goes is stopped (by pid: ChildProcess).
class MissionProcesses {
 public:
  // Starts them: the recorder and the live view first, each once it says on stdout that it is ready, so that they
  // see the whole mission (a lockstep one takes no time to start); then the world and the agents. Throws Exit(1)
  // when one could not start.
  MissionProcesses(const ProcessPlan& plan, const Prepared& p) : sc_(p.sc), out_dir_(p.out_dir) {
    if (!plan.recorder.empty()) {
      recorder_ = startWatcher(plan, plan.recorder, "swarm-spy: recording ").first;
      if (!recorder_) throw Exit(1, "--record: swarm-spy record did not start (its messages are above); no mission was started");
      spdlog::info("recording to {}/recording.mcap", out_dir_);
    }
    if (!plan.viewer.empty()) {
      // Its one line on stdout says where it serves; its log goes to stderr.
      auto [process, url] = startWatcher(plan, plan.viewer, "swarm-view: ");
      if (!process) throw Exit(1, "--view: swarm-view did not start (its messages are above); no mission was started");
      viewer_ = std::move(process);
      spdlog::info("live view: {}", url);
    }
    try {
      ChildProcess::Options wo;
      wo.env = plan.env;
      wo.stdout_file = out_dir_ + "/logs/world.log";
      world_ = std::make_unique<ChildProcess>(plan.world, wo);
      for (std::size_t i = 0; i < plan.agents.size(); ++i) {
        ChildProcess::Options ao;
        ao.env = plan.env;
        ao.stdout_file = agentLog(i);
        agents_.push_back(std::make_unique<ChildProcess>(plan.agents[i], ao));
      }
    } catch (const std::exception& e) {  // a process could not be started: not the input's fault
      throw Exit(1, e.what());
    }
    spdlog::info("mission '{}': world pid {} and {} agents on DDS domain {}; logs in {}/logs", sc_.name, world_->pid(),
                 agents_.size(), p.dds.domain, out_dir_);
  }

  // Until the world exits, Ctrl-C (`stop`) or an agent that exits with bad input (status 2; the world is then
  // stopped): progress meanwhile, and a word for every agent that exits with an error.
  Outcome supervise(const std::atomic<bool>& stop, ProgressDisplay& progress) {
    Outcome out;
    std::vector<bool> reported(agents_.size(), false);
    while (true) {
      if (const auto status = world_->poll()) {
        out.exit_code = *status;
        return out;
      }
      if (stop) {
        out.aborted = true;  // exit 1 (mission failed) unless something could not start
        spdlog::warn("interrupted: stopping the mission");
        world_->stop(std::chrono::seconds(10));  // SIGTERM: the world still writes its report
        out.exit_code = 1;
        return out;
      }
      bool could_not_start = false;
      for (std::size_t i = 0; i < agents_.size(); ++i) {
        const auto s = agents_[i]->poll();
        if (!s || *s == 0 || *s == 128 + SIGTERM || reported[i]) continue;
        reported[i] = true;
        spdlog::error("agent {} exited with status {}: {} (see {})", sc_.agents[i].id, *s, lastLine(agentLog(i)),
                      agentLog(i));
        could_not_start = could_not_start || *s == 2;
      }
      if (could_not_start) {  // bad input to an agent: the mission cannot happen
        world_->stop(std::chrono::seconds(10));
        out.exit_code = 2;
        out.aborted = true;
        return out;
      }
      progress.show(WallClock::now());
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }

  // The agents leave on the world's end-of-mission clock; whoever does not is stopped. Then the live view, and
  // the recorder (SIGTERM: it writes the file's summary and exits).
  void stop(bool aborted) {
    for (auto& a : agents_) {
      if (!a->wait(std::chrono::seconds(aborted ? 2 : 10))) a->stop();
    }
    if (viewer_) viewer_->stop();
    if (recorder_) recorder_->stop(std::chrono::seconds(30));
  }

 private:
  std::string agentLog(std::size_t i) const {
    return out_dir_ + "/logs/agent-" + std::to_string(sc_.agents[i].id) + ".log";
  }
  // The watcher with what follows `ready` on the line where it says so; no process when it did not start.
  static std::pair<std::unique_ptr<ChildProcess>, std::string> startWatcher(const ProcessPlan& plan,
                                                                            const std::vector<std::string>& cmd,
                                                                            const std::string& ready) {
    ChildProcess::Options o;
    o.env = plan.env;
    o.capture_stdout = true;
    try {
      auto process = std::make_unique<ChildProcess>(cmd, o);
      while (auto line = process->readLine(std::chrono::seconds(10))) {
        if (line->rfind(ready, 0) == 0) return {std::move(process), line->substr(ready.size())};
      }
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
    }
    return {};
  }

  const Scenario& sc_;
  const std::string out_dir_;
  std::unique_ptr<ChildProcess> recorder_, viewer_, world_;
  std::vector<std::unique_ptr<ChildProcess>> agents_;
};

// After the processes: what processes that died abruptly left in shared memory (common/dds/shm_ports.hpp), the
// report, the plot and the summary. The exit status.
int finish(const LaunchOptions& o, const Prepared& p, const Outcome& outcome) {
  const dds::ShmRemoved orphans = dds::removeOrphanedShm(p.dds.domain);
  if (orphans.ports + orphans.segments > 0) {
    spdlog::debug("removed {} orphaned shared-memory ports of domain {} and {} segments", orphans.ports, p.dds.domain,
                  orphans.segments);
  }
  std::ifstream in(p.out_dir + "/report.json");
  if (!in) {
    std::string why;
    try {
      std::ifstream failure(p.out_dir + "/start_failure.json");
      if (failure) why = nlohmann::json::parse(failure).value("reason", "") + " (" + p.out_dir + "/start_failure.json); ";
    } catch (const std::exception&) {
    }
    spdlog::error("the world wrote no report (exit status {}): {}see {}/logs/world.log", outcome.exit_code, why,
                  p.out_dir);
    return outcome.exit_code == 0 ? 1 : outcome.exit_code;
  }
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    spdlog::error("{}/report.json: {}", p.out_dir, e.what());
    return 1;
  }
  if (!o.no_plot) {
    ChildProcess::Options po;
    po.stdout_file = p.out_dir + "/logs/plot.log";
    po.env = {{"MPLBACKEND", "Agg"}};
    try {
      ChildProcess plot({"/usr/bin/python3", shareDir() + "/plot_mission.py", p.out_dir}, po);
      const auto s = plot.wait(std::chrono::seconds(60));
      if (!s || *s != 0) spdlog::warn("no trajectories.png (see {}/logs/plot.log)", p.out_dir);
    } catch (const std::exception& e) {
      spdlog::warn("no trajectories.png: {}", e.what());
    }
  }
  printSummary(report, p.out_dir);
  return outcome.aborted ? std::max(outcome.exit_code, 1) : outcome.exit_code;
}

}  // namespace

int launchMission(LaunchOptions o) {
  // A lockstep mission runs as fast as the host can (forest-3: 48 s of flight in 7 s): to be watched, a mission
  // with --view flies in realtime unless --clock says otherwise.
  if (o.view && !o.clock_given) {
    o.clock = "realtime";
    spdlog::info("--view: the mission flies in realtime, to be watched (--clock lockstep: as fast as it can)");
  }
  try {
    const Prepared p = prepare(o);
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::signal(SIGHUP, onSignal);
    const auto wall_start = WallClock::now();
    Outcome outcome;
    {
      MissionProcesses processes(planProcesses(o, p), p);
      ProgressDisplay progress(p, o.clock, wall_start);
      outcome = processes.supervise(g_stop, progress);
      processes.stop(outcome.aborted);
    }  // the progress display's participant goes before the shared memory is cleaned
    return finish(o, p, outcome);
  } catch (const Exit& e) {
    spdlog::error("{}", e.what());
    return e.code;
  }
}

}  // namespace swarm::launch
