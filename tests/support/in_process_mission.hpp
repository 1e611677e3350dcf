#pragma once
// A whole lockstep mission in one process and without DDS: the world's core (simulator/core/WorldCore) and one
// agent per vehicle, each its TickBarrier, AgentCore and OwnSamples, the same code that swarm-world and
// swarm-agent run around their DDS links. The samples travel between them in memory as the IDL samples the
// processes write (world_samples.hpp, own_samples.hpp), so the world decides the start, the end and every
// fault rule as it does over DDS, and a mission flies to the same ground truth, byte for byte.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "agent/core/agent_core.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::test {

struct InProcessResult {
  double sim_time = 0.0;            // [s]
  bool success = false;             // the world's verdict (report.json's "success")
  bool all_reached = false;         // every vehicle reached its goal (by ground truth)
  int collisions = 0;               // contact episodes that count (obstacle, ground, vehicle)
  double min_separation = 1e9;      // centre to centre over the mission [m]
  std::vector<double> path_length;  // flown until the goal, per agent in scenario order [m]
  std::string end_reason;
  nlohmann::json report;  // the world's mission report
};

// Sees every agent's core with the inputs and outputs of each of its ticks.
using TickObserver = std::function<void(const agent::AgentCore&, const agent::TickInput&, const agent::TickOutput&)>;

struct InProcessOptions {
  double timeout_s = 0.0;  // > 0 overrides the scenario's mission timeout [s of sim time]
  std::string out_dir;     // when set, the mission's files go there (ground_truth.csv, events.jsonl, ...)
  TickObserver observe;    // optional
};

// Flies `scenario` in lockstep until the world ends the mission (every vehicle still in it at its goal, none
// left, or the timeout).
InProcessResult flyInProcess(const Scenario& scenario, const InProcessOptions& options);
inline InProcessResult flyInProcess(const Scenario& scenario, double timeout_s, const TickObserver& observe = {}) {
  return flyInProcess(scenario, InProcessOptions{timeout_s, "", observe});
}

}  // namespace swarm::test
