#pragma once
// A whole mission in one process and without DDS: the world's tick (simulator/sim/WorldSim) and one
// AgentCore per vehicle, stepped in lockstep with the semantics of the DDS run (at tick k every agent sees
// what its peers published at tick k-1; the scan cast at tick 0 is handed over at tick 1). For tests of the
// core and of whole-mission behaviour that need neither processes nor a middleware.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "agent/core/agent_core.hpp"
#include "common/scenario/scenario.hpp"

namespace swarm::test {

struct InProcessResult {
  double sim_time = 0.0;            // [s]
  bool all_reached = false;         // every agent's state machine reached its goal
  int collisions = 0;               // contact episodes that count (obstacle, ground, vehicle)
  double min_separation = 1e9;      // centre to centre over the mission [m]
  std::vector<double> path_length;  // flown, per agent in scenario order [m]
  std::string ground_truth;         // t,id,x,y,z per tick and vehicle (%.17g)
};

// Flies `scenario` until every agent reached its goal, a collision, or `timeout_s` of sim time. `observe`
// (optional) sees every agent's core with the inputs and outputs of each of its ticks.
using TickObserver = std::function<void(const agent::AgentCore&, const agent::TickInput&, const agent::TickOutput&)>;
InProcessResult flyInProcess(const Scenario& scenario, double timeout_s, const TickObserver& observe = {});

}  // namespace swarm::test
