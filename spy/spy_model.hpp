#pragma once
// swarm-spy's logic without DDS: what it knows of participants and endpoints, rate and bandwidth statistics,
// and how samples (as JSON trees, see idl_json.hpp) are selected, summarised and printed. The DDS side
// (spy_node.hpp) only fills these in; tests drive them with made-up data.

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace swarm::spy {

// --- participants -------------------------------------------------------------------------------------

enum class Liveness { kAlive, kLost, kLeft };  // lost: its lease expired (killed, hung, unplugged); left: said bye
const char* livenessName(Liveness l);

struct ParticipantInfo {
  std::string guid;      // GUID prefix, hex
  std::string name;      // the participant's name ("swarm-agent-3")
  std::string host;      // from the skyswarm.host property ("" when the process does not announce it)
  long pid = -1;         // from the skyswarm.pid property (-1 when not announced)
  double lease_s = 0.0;  // its participant lease: lost when nothing was heard from it for this long [s]
  Liveness liveness = Liveness::kAlive;
  // The agent ids its samples on the agents' topics spoke for while the spy listened (sorted). An agent
  // speaks for its own id only; the world and tools for none.
  std::vector<std::uint32_t> speaks_for;
};

// "world", "agent 3", "launcher", "spy" or "unknown", from a skyswarm participant name.
std::string roleOf(const std::string& participant_name);

// One line per participant, sorted by role (world, agents by id, launcher, spies, others), with the ids it
// speaks for; then a warning for every id that more than one live participant speaks for, and for a
// participant that speaks for an id its name does not claim. (The swarm keeps to the first process that spoke
// for an id and drops the others' samples; which one was first is in the world's report, rejected_commands.)
std::string participantsTable(std::vector<ParticipantInfo> participants);

// --- endpoints and topics -----------------------------------------------------------------------------

struct EndpointInfo {
  bool writer = true;
  std::string guid;         // full GUID, hex
  std::string participant;  // its participant's name (or GUID prefix when not discovered)
  std::string topic, type;
  std::string reliability;            // "reliable" / "best effort"
  std::string durability;             // "volatile" / "transient local" / ...
  std::string history;                // not announced by DDS discovery: from the QoS profile file, when known
  std::string deadline;               // "infinite" or seconds
  std::string liveliness;             // kind and lease
  std::string partitions;             // comma separated, "" for the default partition
  std::string ownership;              // "shared" / "exclusive"
  std::vector<std::string> locators;  // unicast locators (info -v)
};

struct TopicSummary {
  std::string topic, type;
  int writers = 0, readers = 0;
  std::optional<double> rate_hz;  // measured samples per second over all writers
};

std::vector<TopicSummary> summarizeTopics(const std::vector<EndpointInfo>& endpoints,
                                          const std::map<std::string, double>& rates_hz);
std::string topicsTable(const std::vector<TopicSummary>& topics);
// Every endpoint on `topic` with its QoS; `verbose` adds GUIDs and locators.
std::string infoText(const std::string& topic, const std::vector<EndpointInfo>& endpoints, bool verbose);

// --- rates and bandwidth (ros2 topic hz / bw) ---------------------------------------------------------

struct RateStats {
  std::size_t count = 0;
  double rate_hz = 0.0;                          // (count - 1) / (last - first arrival)
  double min_s = 0.0, max_s = 0.0, std_s = 0.0;  // intervals between arrivals [s]
  double bytes_per_s = 0.0;                      // serialized bytes per second
  double mean_bytes = 0.0;
};

class RateMeter {
 public:
  // A sample of `key` (agent_id) arrived at `t` (seconds on any monotonic clock) with `bytes` of payload.
  void add(std::uint32_t key, double t, std::size_t bytes);
  // All keys together: the intervals of the merged arrivals, the sum of the per-key rates and bandwidths.
  RateStats total() const;
  std::map<std::uint32_t, RateStats> perKey() const;

 private:
  struct Series {
    std::vector<double> t;
    std::size_t bytes = 0;
  };
  static RateStats stats(const Series& s);
  std::map<std::uint32_t, Series> by_key_;
  Series all_;
};

// The hz (rates and intervals) or bw (bandwidth and sizes) table: one line per agent, then the total.
std::string hzTable(const RateMeter& meter);
std::string bwTable(const RateMeter& meter);

// --- samples ------------------------------------------------------------------------------------------

// Arrays longer than `max_items` become {"length": n, "first": [the first 3], "min": .., "max": ..} (min and max
// for arrays of numbers): a lidar scan prints as a summary unless --full.
nlohmann::json summarized(const nlohmann::json& sample, std::size_t max_items = 16);
// The member at a dotted path ("position.x", "waypoints.0.y"); nullopt when there is none.
std::optional<nlohmann::json> field(const nlohmann::json& sample, const std::string& path);
// YAML-like text (ros2 topic echo's style), ending with a newline.
std::string toYaml(const nlohmann::json& value);

}  // namespace swarm::spy
