#pragma once
// One tick's planner internals as JSON, for a plot (swarm-agent --replay FILE --id K --dump-tick T; drawn by
// scripts/plot_tick.py): the front end's newest search (its RRT tree, the path it found, the guidance path
// shared with peers), and the back end's replan at this tick (the min-snap polynomial, the optimiser's start
// and result with every evaluation's cost and the weighted cost terms, the peers' trajectories it planned
// against).

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "agent/core/agent_core.hpp"

namespace swarm::agent {

// The internals of the tick just stepped, when its back end ran at that tick; nullopt otherwise.
std::optional<nlohmann::json> dumpTick(const AgentCore& core, const TickInput& in);

}  // namespace swarm::agent
