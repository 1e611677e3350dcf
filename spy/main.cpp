// swarm-spy: inspect a running swarm, like `ros2 node list` / `ros2 topic list|echo|hz|bw|info` and Fast DDS
// Spy. Passive: it only ever reads (best effort where it can), so it changes nothing in a lockstep run.
//   swarm-spy participants            every process on the domain: role, host, pid, alive / lost / left, the
//                                     agent ids its samples speak for (and a warning where two speak for one)
//   swarm-spy topics                  every topic: type, writers, readers, measured rate
//   swarm-spy echo TOPIC              samples as YAML (or --json lines); --agent K --count N --field a.b --full
//   swarm-spy hz TOPIC / bw TOPIC     rate / bandwidth per agent and in total
//   swarm-spy info TOPIC [-v]         every endpoint with its QoS
//   swarm-spy record [--out F.mcap]   every topic to MCAP until Ctrl-C; --topics T.. --no-scans --duration S
//                                     --scenario FILE (attached, for replay)
//   swarm-spy play FILE.mcap          write a recording back onto the domain; --rate R, --wait S
// Common options, before or after the verb: --domain N (or SWARM_DOMAIN), --qos-profile (default localhost-udp:
// no shared memory, so a killed spy leaves nothing behind), --qos-file. Exit status (spy_verbs.hpp): 0; 1 when
// nothing arrived within --timeout or on a DDS error; 2 on bad arguments.
#include "spy/spy_args.hpp"
#include "spy/spy_verbs.hpp"

int main(int argc, char** argv) {
  const swarm::spy::ParsedSpyArgs parsed = swarm::spy::parseSpyArgs(argc, argv);
  if (!parsed.args) return parsed.exit_code;
  return swarm::spy::runSpy(*parsed.args);
}
