#pragma once
// The scenario's world as swarm/world carries it (idl/world.idl, WorldDescription): for watchers only, never
// for agents. A plain conversion: no DDS entity is involved.

#include "common/scenario/scenario.hpp"
#include "idl/world.h"

namespace swarm::sim {

WorldDescription describeWorld(const Scenario& scenario);

}  // namespace swarm::sim
