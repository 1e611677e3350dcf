#pragma once
// Where an installed (or built) skyswarm finds its data: relative to the running binary, never a source-tree
// path compiled in. Layout (FHS, the same in build/ and under an install prefix):
//   <prefix>/bin/swarm-*                           the executables
//   <prefix>/share/skyswarm/qos/skyswarm_qos.xml   the QoS profiles
//   <prefix>/share/skyswarm/scenarios/*.yaml       the shipped scenarios
//   <prefix>/share/skyswarm/plot_mission.py        the launcher's plot

#include <string>

namespace swarm {

// The folder of the running executable (from /proc/self/exe).
std::string executableDir();
// <prefix>/share/skyswarm, where <prefix> is the executable's folder's parent.
std::string shareDir();
// A scenario argument: an existing file as given, else a shipped scenario by name ("forest-3" or
// "forest-3.yaml" in shareDir()/scenarios); the argument unchanged when neither exists (the loader then says
// the file is missing).
std::string resolveScenario(const std::string& argument);

}  // namespace swarm
