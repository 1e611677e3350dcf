#pragma once
// Fast DDS's shared-memory transport keeps its files under /dev/shm:
//   - one per port (`fastrtps_port<N>`, with `sem.fastrtps_port<N>_mutex`). A port whose listener lives has a
//     lock file (`fastrtps_port<N>_el`, or `_sl`) that the listener holds with flock(2). A process that dies
//     abruptly (SIGKILL) leaves the ports it had opened as a sender behind without any lock file, and
//     `fastdds shm clean` only looks at lock files, so those stay forever;
//   - one segment per participant (`fastrtps_<16 hex digits>`), whose lock file (`..._el`) the participant
//     takes before it creates the segment and holds until it removes it: a segment whose lock nobody holds
//     belongs to a process that died.

#include <string>

namespace swarm::dds {

// The UDP/SHM port numbers Fast DDS uses on `domain`: 7400 + 250 * domain + [0, 250).
int firstPortOf(int domain);

struct ShmRemoved {
  int ports = 0, segments = 0;
};

// Removes what processes that died abruptly left in `dir`: the shared-memory ports of `domain` that no live
// listener holds, and every segment (of any domain: a segment does not say) whose lock no live process holds.
// Call it once every process of a mission on that domain has ended (the launcher, tests); files that live
// participants, in this process or another, hold stay.
ShmRemoved removeOrphanedShm(int domain, const std::string& dir = "/dev/shm");

}  // namespace swarm::dds
