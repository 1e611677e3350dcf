#pragma once
// swarm-spy record's file side, free of DDS: samples in (as the spy's streams hand them over, in CDR), an MCAP
// file out (common/record/mcap.hpp) that Foxglove and Lichtblick open as it is.
//
// - One schema per IDL type: encoding "omgidl", the wire's whole IDL text (idl/*.idl in one, idl_text.hpp),
//   named like the type (swarm::Pose). Message encoding "cdr": each sample's CDR bytes with their encapsulation.
// - One channel per topic, agent and writer, named like the topic, with metadata agent_id, partition (agent-K
//   for a vehicle's topics, "" for the world's) and writer (the writing participant's GUID prefix).
// - log_time: when the sample arrived (the system clock, ns since the Unix epoch); publish_time: its DDS
//   source timestamp (the writer's clock when it wrote it).
// - A metadata record "skyswarm" (the build's commit, the QoS profile, the domain, the recorder, and what the
//   launcher flew the mission with: clock, command, references; swarm-agent --replay reads the command), and the
//   scenario as flown as the attachment "scenario.yaml", when given.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "common/record/mcap.hpp"
#include "spy/spy_node.hpp"

namespace swarm::spy {

struct RecordingInfo {
  std::string qos_profile;
  int domain = 0;
  std::string scenario_name;  // the attachment's name: scenario.yaml
  std::string scenario_yaml;  // empty: no attachment
  // More of the skyswarm metadata record: what the launcher ran the mission with (clock, command, ...).
  std::map<std::string, std::string> mission;
};

class Recorder {
 public:
  // Creates `path` (throws std::runtime_error naming it when it cannot).
  Recorder(const std::string& path, const RecordingInfo& info);
  // `arrival_system_ns`: when it arrived, on the system clock.
  void add(const std::string& topic, const Stream& stream, const Sample& sample, std::uint64_t arrival_system_ns);
  // Writes the summary; the file is complete after this.
  void close();
  std::uint64_t messages() const { return writer_.statistics().message_count; }

 private:
  record::McapWriter writer_;
  std::map<std::string, std::uint16_t> schemas_;  // by type name
  std::map<std::tuple<std::string, std::uint32_t, std::string>, std::uint16_t> channels_;  // topic, agent, writer
  std::map<std::uint16_t, std::uint32_t> sequence_;  // by channel
};

// The build's commit (git describe at configure time), or "unknown".
const char* buildCommit();

}  // namespace swarm::spy
