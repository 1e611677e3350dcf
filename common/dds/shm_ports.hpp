#pragma once
// Fast DDS's shared-memory transport keeps one file per port under /dev/shm (`fastrtps_port<N>`, with
// `sem.fastrtps_port<N>_mutex`). A port whose listener lives has a lock file (`fastrtps_port<N>_el`, or `_sl`)
// that the listener holds. A process that dies abruptly (SIGKILL) leaves the ports it had opened as a sender
// behind without any lock file, and `fastdds shm clean` only looks at lock files, so those stay forever.

#include <string>

namespace swarm::dds {

// The UDP/SHM port numbers Fast DDS uses on `domain`: 7400 + 250 * domain + [0, 250).
int firstPortOf(int domain);

// Removes the shared-memory ports of `domain` (in `dir`) that no live listener holds: call it once every
// process of a mission on that domain has ended (the launcher, tests). Ports this process listens on stay.
// Returns the number of ports removed.
int removeOrphanedPorts(int domain, const std::string& dir = "/dev/shm");

}  // namespace swarm::dds
