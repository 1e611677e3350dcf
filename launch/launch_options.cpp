#include "launch/launch_options.hpp"

#include <CLI/CLI.hpp>

namespace swarm::launch {

ParsedArgs parseLaunchArgs(int argc, char** argv) {
  CLI::App app("swarm-launch: run a skyswarm mission on this host (one world, one agent process per vehicle)");
  LaunchOptions o;
  app.add_option("scenario", o.scenario, "scenario YAML file, or a shipped scenario by name (forest-3)")->required();
  app.add_option("--out", o.out_dir, "output folder (default out/<scenario name>)");
  app.add_option("--clock", o.clock, "lockstep (default) or realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--realtime-factor", o.realtime_factor, "realtime mode: sim seconds per wall second")
      ->check(CLI::Range(0.01, 1000.0));
  app.add_option("--domain", o.domain, "DDS domain id (default: a free one in [1, 99])")->check(CLI::Range(0, 232));
  app.add_option("--qos-profile", o.qos_profile,
                 "participant QoS profile for every process: localhost (default), localhost-udp (no shared memory) "
                 "or network (default: SWARM_QOS_PROFILE or localhost)");
  app.add_option("--qos-file", o.qos_file, "Fast DDS XML profile file (default: SWARM_QOS_FILE or the built-in one)");
  app.add_option("--interface", o.net_interface,
                 "with --qos-profile network: UDP only on this interface (name or IPv4 address), passed on");
  app.add_option("--discovery-server", o.discovery_server, "HOST:PORT of a discovery server, passed on");
  app.add_option("--timeout", o.timeout_s, "mission timeout [s of sim time] (default: the scenario's)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--references", o.references,
                 "fly given trajectories: DIR/agent-<id>.json per agent (common/scenario/reference_file.hpp)");
  app.add_option("--command", o.command,
                 "what every agent commands: auto (rotor speeds in lockstep, setpoints in realtime; the default), "
                 "rotor-speeds or setpoints (swarm-agent --command)")
      ->check(CLI::IsMember({"auto", "rotor-speeds", "setpoints"}));
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error");
  app.add_flag("--no-plot", o.no_plot, "do not draw trajectories.png");
  app.add_flag("--view", o.view,
               "watch the mission live: start swarm-view with it and print the page's URL (Foxglove and Lichtblick "
               "connect to the same port)");
  app.add_option("--view-port", o.view_port, "with --view: the page's and the Foxglove protocol's port")
      ->check(CLI::Range(0, 65535));
  app.add_option("--view-bind", o.view_bind, "with --view: the address it listens on (127.0.0.1: this machine only)");
  app.add_flag("--record", o.record,
               "record every topic to OUT/recording.mcap (swarm-spy record, with the scenario attached): open it in "
               "Foxglove or Lichtblick, or play it back");
  app.add_option("--secure", o.secure,
                 "DDS Security with the swarm credentials in DIR, made there for the scenario if DIR is missing or "
                 "empty (default: SWARM_SECURITY_DIR)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return {std::nullopt, app.exit(e) == 0 ? 0 : 2};
  }
  o.clock_given = app.count("--clock") > 0;
  return {o, 0};
}

}  // namespace swarm::launch
