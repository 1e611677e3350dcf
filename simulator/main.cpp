// swarm-world: the one process that knows the truth. It wires the world's core (simulator/core: physics, the
// agents' slots, the end rules, the report; no DDS) to its DDS link and schedulers (simulator/node/world_node).
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>

#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/log/log.hpp"
#include "common/scenario/scenario.hpp"
#include "simulator/node/world_node.hpp"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

struct WorldArgs {
  std::string scenario_file, clock = "lockstep", out_dir, log_level = "info";
  double realtime_factor = 1.0, timeout = 0.0;
  int serve_discovery = 0;
  bool list_agents = false, resume = false;
  swarm::dds::DdsFlags dds_flags;
};

// The arguments, or the status to exit with now (0 after --help, 2 for a bad command line).
std::optional<WorldArgs> parseWorldArgs(int argc, char** argv, int& exit_code) {
  CLI::App app("swarm-world: ODE physics, lidar, collisions, clock and mission report for a skyswarm mission");
  WorldArgs a;
  app.add_option("--scenario", a.scenario_file, "scenario YAML file, or a shipped scenario by name (forest-3)")
      ->required();
  app.add_option("--clock", a.clock, "lockstep (default) or realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--realtime-factor", a.realtime_factor, "realtime mode: sim seconds per wall second")
      ->check(CLI::Range(0.01, 1000.0));
  app.add_option("--out", a.out_dir, "output folder (default out/<scenario name>)");
  app.add_option("--timeout", a.timeout, "override the scenario's mission timeout [s of sim time]")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--log-level", a.log_level, "trace, debug, info, warn, error");
  app.add_option("--serve-discovery", a.serve_discovery,
                 "be the swarm's discovery server on this UDP port (with --interface: on that address), for "
                 "networks without multicast; agents then take --discovery-server THIS_HOST:PORT")
      ->check(CLI::Range(1, 65535));
  app.add_flag("--resume", a.resume,
               "continue the mission that a killed world left in --out (from the last complete tick of its "
               "ground_truth.csv) instead of starting one; the agents go on where they were");
  app.add_flag("--list-agents", a.list_agents,
               "check the scenario, print 'scenario NAME' and one 'agent ID' line per vehicle, and exit (for "
               "scripts/swarm compose)");
  a.dds_flags.addTo(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    exit_code = app.exit(e) == 0 ? 0 : 2;
    return std::nullopt;
  }
  return a;
}

// Loads the scenario and flies its mission (or lists its agents). Exit 0 on success, 1 for a failed mission
// or anything not the input's fault, 2 for bad input.
int world(const WorldArgs& a) {
  try {
    swarm::log::init("swarm-world", a.log_level);
    const std::string scenario_file = swarm::resolveScenario(a.scenario_file);
    const swarm::Scenario scenario = swarm::loadScenarioFile(scenario_file);
    if (a.list_agents) {
      std::printf("scenario %s\n", scenario.name.c_str());
      for (const swarm::AgentSpec& agent : scenario.agents) std::printf("agent %d\n", agent.id);
      return 0;
    }
    swarm::dds::DdsOptions dds = a.dds_flags.finish();
    dds.serve_discovery_port = a.serve_discovery;
    swarm::sim::WorldOptions options;
    options.lockstep = a.clock == "lockstep";
    options.realtime_factor = a.realtime_factor;
    options.out_dir = a.out_dir.empty() ? "out/" + scenario.name : a.out_dir;
    options.timeout_s = a.timeout;
    options.resume = a.resume;
    options.scenario_file = scenario_file;
    swarm::terminateWithLauncher();
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    spdlog::info("scenario '{}' from {}: {} agents, {} obstacles; DDS domain {} (profile {} of {})", scenario.name,
                 scenario_file, scenario.agents.size(), scenario.obstacles.size(), dds.domain, dds.profile,
                 dds.qos_file);
    return static_cast<int>(swarm::sim::runWorld(scenario, dds, options, g_stop));
  } catch (const swarm::ScenarioError& e) {  // bad input: exit 2
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {  // a bad flag or file (DDS options, a reference file, --resume)
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {  // anything else failed: not the input's fault
    spdlog::error("{}", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  int exit_code = 0;
  const std::optional<WorldArgs> args = parseWorldArgs(argc, argv, exit_code);
  return args ? world(*args) : exit_code;
}
