#pragma once
// swarm-spy's command line: the verb and its options (spy_verbs.hpp carries them out).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/options.hpp"

namespace swarm::spy {

enum class Verb { kParticipants, kTopics, kEcho, kHz, kBw, kInfo, kRecord, kPlay };

struct SpyArgs {
  Verb verb = Verb::kParticipants;
  dds::DdsFlags dds{"localhost-udp"};  // no shared memory: a killed spy leaves nothing behind
  double discovery_s = 3.0;            // participants, topics, info: listen this long
  std::string topic;                   // echo, hz, bw, info
  std::optional<std::uint32_t> agent;  // echo, hz, bw: only this agent_id
  // echo
  std::optional<int> count;
  double timeout_s = 10.0;
  bool json = false, full = false;
  std::string field;
  // hz, bw, record
  std::optional<double> duration;
  double every_s = 2.0;
  // info
  bool verbose = false;
  // record
  std::string out = "recording.mcap";
  std::vector<std::string> record_topics;
  bool no_scans = false;
  std::string scenario_file;
  std::vector<std::string> meta;  // KEY=VALUE
  // play
  std::string play_file;
  double rate = 1.0, wait_s = 1.0;
};

// The arguments, or the status to exit with now (0 after --help, 2 for a bad command line or an unknown topic;
// it said why).
struct ParsedSpyArgs {
  std::optional<SpyArgs> args;
  int exit_code = 0;
};
ParsedSpyArgs parseSpyArgs(int argc, char** argv);

}  // namespace swarm::spy
