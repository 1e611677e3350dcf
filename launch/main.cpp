// swarm-launch SCENARIO: the whole mission on this host, one world and one agent process per vehicle
// (mission_launch.hpp says what it does, in order). Exits like the world: 0 success, 1 mission failed, 2 bad
// input or a process that could not start.
#include "common/log/log.hpp"
#include "launch/launch_options.hpp"
#include "launch/mission_launch.hpp"

int main(int argc, char** argv) {
  const swarm::launch::ParsedArgs args = swarm::launch::parseLaunchArgs(argc, argv);
  if (!args.options) return args.exit_code;
  swarm::log::init("swarm-launch", args.options->log_level);
  return swarm::launch::launchMission(*args.options);
}
