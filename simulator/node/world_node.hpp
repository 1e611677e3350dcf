#pragma once
// swarm-world's DDS node: runs a WorldSim under the lockstep or realtime clock, converts and validates
// commands and status samples, publishes clock, ground truth, scans and collision events, and writes the
// mission report and the ground-truth log when the mission ends.

#include <atomic>
#include <cstdint>
#include <string>

#include "common/dds/options.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::sim {

struct WorldOptions {
  bool lockstep = true;
  double realtime_factor = 1.0;  // realtime mode: sim seconds per wall second
  std::string out_dir;           // report.json, ground_truth.csv
  double timeout_s = 0.0;        // > 0 overrides the scenario's mission timeout [s of sim time]
  // Continue the mission a killed world left in out_dir (its ground_truth.csv and events.jsonl) instead of
  // starting one: vehicles where the log ends, agents joining at that tick.
  bool resume = false;
  std::string scenario_file;  // where the scenario came from (for the report)
};

// Exit status 2 is kept for bad input (main.cpp): a mission whose agents never joined failed (1).
enum class WorldExit { kSuccess = 0, kMissionFailed = 1, kCouldNotStart = 1 };

// Runs one mission to its end. `stop` (set from a signal handler) ends it early as a failure.
WorldExit runWorld(const Scenario& scenario, const dds::DdsOptions& dds, const WorldOptions& options,
                   const std::atomic<bool>& stop);

}  // namespace swarm::sim
