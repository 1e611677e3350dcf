#pragma once
// Every skyswarm sample as a JSON tree (member names as in idl/, enums by their IDL names), for swarm-spy's
// echo. Plain conversions of the generated types: no DDS entity is involved.

#include <nlohmann/json.hpp>

#include "idl/agent.h"
#include "idl/world.h"

namespace swarm::spy {

nlohmann::json toJson(const Clock& s);
nlohmann::json toJson(const GroundTruth& s);
nlohmann::json toJson(const LidarScan& s);
nlohmann::json toJson(const ControlCommand& s);
nlohmann::json toJson(const CollisionEvent& s);
nlohmann::json toJson(const Pose& s);
nlohmann::json toJson(const Path& s);
nlohmann::json toJson(const Priority& s);
nlohmann::json toJson(const Trajectory& s);
nlohmann::json toJson(const Status& s);
nlohmann::json toJson(const WorldDescription& s);
nlohmann::json toJson(const FleetTruth& s);

}  // namespace swarm::spy
