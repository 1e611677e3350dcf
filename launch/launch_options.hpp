#pragma once
// swarm-launch's command line.

#include <optional>
#include <string>

namespace swarm::launch {

struct LaunchOptions {
  std::string scenario;  // a YAML file, or a shipped scenario by name
  std::string out_dir;   // "": out/<scenario name>
  std::string clock = "lockstep";
  bool clock_given = false;  // --clock was on the command line (--view picks realtime otherwise)
  double realtime_factor = 1.0;
  std::optional<int> domain;  // none: a free one in [1, 99]
  std::string qos_profile, qos_file, net_interface, discovery_server;
  double timeout_s = 0.0;  // 0: the scenario's
  std::string references;  // DIR/agent-<id>.json per agent
  std::string command = "auto";
  std::string log_level = "info";
  bool no_plot = false;
  bool view = false;
  int view_port = 8765;
  std::string view_bind = "127.0.0.1";
  bool record = false;
  std::string secure;  // the credentials folder ("": SWARM_SECURITY_DIR, or none)
};

// The options, or the status to exit with now (0 after --help, 2 for a bad command line; CLI11 said why).
struct ParsedArgs {
  std::optional<LaunchOptions> options;
  int exit_code = 0;
};
ParsedArgs parseLaunchArgs(int argc, char** argv);

}  // namespace swarm::launch
