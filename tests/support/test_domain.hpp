#pragma once
// Every test that starts DDS gets a domain id of its own, so tests running in parallel never see each
// other: ids are claimed with a lock file (held until the process ends) in a range apart from the default 0.

#include <string>

namespace swarm::test {

// A free domain id in [100, 199], claimed for the rest of this process's life.
int claimDomain();

// Absolute path of a file under tests/data.
std::string dataPath(const std::string& relative);
// Absolute path of a built executable in build/bin.
std::string binPath(const std::string& name);

}  // namespace swarm::test
