#pragma once
// Fast DDS's shared-memory transport keeps its files under /dev/shm:
//   - one per port (`fastrtps_port<N>`, with `sem.fastrtps_port<N>_mutex`). A port whose listener lives has a
//     lock file (`fastrtps_port<N>_el`, or `_sl`) that the listener holds with flock(2). A process that dies
//     abruptly (SIGKILL) leaves the ports it had opened as a sender behind without any lock file, and
//     `fastdds shm clean` only looks at lock files, so those stay forever;
//   - one segment per participant (`fastrtps_<16 hex digits>`), whose lock file (`..._el`) the participant
//     takes before it creates the segment and holds until it removes it: a segment whose lock nobody holds
//     belongs to a process that died.

#include <optional>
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

// The lowest participant id below `max_ids` on `domain` whose ports nothing has used since they were last
// cleaned: no shared-memory port file in `dir` for its user unicast port (7411 + 250 domain + 2 id), and its
// two UDP unicast ports (7410 and 7411 + ...) free. nullopt when there is none.
//
// Why: Fast DDS 2.9 gives a new participant the first port whose UDP socket is free, and takes over a dead
// listener's shared-memory port of that number (it removes the file and makes a new one). A live writer that
// had sent to the dead process keeps the old port mapped and only notices the swap if the dead listener was
// blocked waiting when it died; if it died while handling a message, that writer's samples go into the old
// port's ring for good, and the new process (an agent restarted with its id) never hears the world. A port
// number nobody used avoids that (common/dds/participant.cpp).
std::optional<int> unusedParticipantId(int domain, int max_ids, const std::string& dir = "/dev/shm");

}  // namespace swarm::dds
