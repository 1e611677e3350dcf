// swarm-world: the one process that knows the truth. See simulator/node/world_node.hpp.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>

#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/log/log.hpp"
#include "common/scenario/scenario.hpp"
#include "simulator/node/world_node.hpp"

namespace {
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app("swarm-world: ODE physics, lidar, collisions, clock and mission report for a skyswarm mission");
  std::string scenario_file, clock = "lockstep", out_dir, log_level = "info";
  double realtime_factor = 1.0, timeout = 0.0;
  int serve_discovery = 0;
  bool list_agents = false, resume = false;
  swarm::dds::DdsFlags dds_flags;
  app.add_option("--scenario", scenario_file, "scenario YAML file, or a shipped scenario by name (forest-3)")
      ->required();
  app.add_option("--clock", clock, "lockstep (default) or realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--realtime-factor", realtime_factor, "realtime mode: sim seconds per wall second")
      ->check(CLI::Range(0.01, 1000.0));
  app.add_option("--out", out_dir, "output folder (default out/<scenario name>)");
  app.add_option("--timeout", timeout, "override the scenario's mission timeout [s of sim time]")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
  app.add_option("--serve-discovery", serve_discovery,
                 "be the swarm's discovery server on this UDP port (with --interface: on that address), for "
                 "networks without multicast; agents then take --discovery-server THIS_HOST:PORT")
      ->check(CLI::Range(1, 65535));
  app.add_flag("--resume", resume,
               "continue the mission that a killed world left in --out (from the last complete tick of its "
               "ground_truth.csv) instead of starting one; the agents go on where they were");
  app.add_flag("--list-agents", list_agents,
               "check the scenario, print 'scenario NAME' and one 'agent ID' line per vehicle, and exit (for "
               "scripts/swarm compose)");
  dds_flags.addTo(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    swarm::log::init("swarm-world", log_level);
    scenario_file = swarm::resolveScenario(scenario_file);
    const swarm::Scenario scenario = swarm::loadScenarioFile(scenario_file);
    if (list_agents) {
      std::printf("scenario %s\n", scenario.name.c_str());
      for (const swarm::AgentSpec& a : scenario.agents) std::printf("agent %d\n", a.id);
      return 0;
    }
    swarm::dds::DdsOptions dds = dds_flags.finish();
    dds.serve_discovery_port = serve_discovery;
    swarm::sim::WorldOptions options;
    options.lockstep = clock == "lockstep";
    options.realtime_factor = realtime_factor;
    options.out_dir = out_dir.empty() ? "out/" + scenario.name : out_dir;
    options.timeout_s = timeout;
    options.resume = resume;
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
  } catch (const std::invalid_argument& e) {  // a bad flag or file (DDS options, a reference file)
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {  // anything else failed: not the input's fault
    spdlog::error("{}", e.what());
    return 1;
  }
}
