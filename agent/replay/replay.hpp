#pragma once
// One agent re-run offline from a recording (swarm-agent --replay FILE --id K), with no world and no DDS.
//
// The recording (spy/recorder.hpp) holds every sample of the mission as it travelled and the scenario as
// flown. The replay feeds agent K's inputs, in the order the recorder received them, to the same TickBarrier
// the live agent's link uses (the clock, K's ground truth and scans, its peers' poses, paths, trajectories and
// priority messages), steps a fresh AgentCore with each tick it hands over, numbers the answer with the same
// OwnSamples, and compares every sample with the one K sent: commands, poses, paths, priority messages and
// trajectories, as CDR bytes. From a lockstep recording they are byte-identical; the first that is not is the
// divergence (its tick, topic, field, recorded and replayed value).
//
// Only K's first process is replayed (a restarted agent's second process starts from its own state, which is
// not in the file). How many times K answered the world's waiting phase is read from its recorded commands:
// it depends on arrival times, and changes nothing but the numbering of K's samples.

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>

#include "agent/core/agent_core.hpp"
#include "common/math/bspline.hpp"

namespace swarm::agent {

// The file cannot be replayed (not a readable recording, no scenario attached, no such agent): exit 2.
class ReplayInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ReplayOptions {
  std::uint32_t id = 0;
  // Planner parameters overriding the recorded scenario's: a YAML mapping, or a file holding one (a what-if
  // run). Checked like the scenario's own `planner:` section.
  std::string planner;
  AgentCore::CommandMode command = AgentCore::CommandMode::kAuto;  // the recorded run's, from its metadata
  bool command_given = false;                                      // false: take it from the recording
  std::optional<UniformBSpline> reference;                         // --reference, as the recorded run had it
  // Write the planner's internals at this tick (the first replan at or after it) as JSON to dump_file.
  std::optional<double> dump_time;
  std::string dump_file;
};

struct Divergence {
  std::uint64_t tick = 0;
  double time = 0.0;  // sim time of the tick [s]
  std::string topic;  // swarm/control, swarm/pose, ...
  std::string field;  // the first field that differs ("rotor_speed[2]"), or "(missing)" / "(extra)"
  std::string recorded, replayed;
};

struct ReplayResult {
  bool lockstep = true;
  std::uint64_t ticks = 0;                       // ticks stepped (waiting-phase answers included)
  std::map<std::string, std::uint64_t> matched;  // samples byte-identical, by topic
  std::uint64_t unrecorded = 0;  // replayed samples the recorder had not received (it started late), not compared
  std::optional<Divergence> divergence;
  std::string stalled;  // where the inputs ran out (a tick whose barrier never opened), or ""
  std::string note;     // what was not replayed (a second process of the agent), or ""
  bool dumped = false;
  std::uint64_t dump_tick = 0;  // the tick dumped
};

// Throws ReplayInputError for a file that cannot be replayed.
ReplayResult replayAgent(const std::string& file, const ReplayOptions& options);

}  // namespace swarm::agent
