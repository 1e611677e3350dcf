#pragma once
// The whole mission on this host (swarm-launch), in the order it happens:
//   prepare         the scenario, the reference files, the output folder, the DDS options and the credentials
//                   are checked (exit 2) before anything starts;
//   planProcesses   the command line of every process;
//   MissionProcesses  the recorder and the live view first (so that they see the whole mission), the world and
//                   one agent per vehicle on a DDS domain of their own; while the world runs it is watched for
//                   Ctrl-C and for an agent that exits with bad input; every process it started is stopped by pid
//                   when it goes (the children also get SIGTERM from the kernel should the launcher die);
//   ProgressDisplay the mission's time and how many vehicles are at their goal, from the world's own topics;
//   finish          shared memory left by killed processes is removed, the report read, trajectories.png
//                   plotted and the summary printed.

#include "launch/launch_options.hpp"

namespace swarm::launch {

// Exits like the world: 0 success, 1 mission failed, 2 bad input or an agent that could not start.
int launchMission(LaunchOptions options);

}  // namespace swarm::launch
