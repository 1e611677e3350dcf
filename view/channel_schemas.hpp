#pragma once
// The JSON schemas (jsonschema) swarm-view advertises with its channels: Foxglove's well-known message types
// as far as the bridge fills them in (the names are Foxglove's, so its 3-D panel draws them with no
// extension), the bridge's own status messages, and one per raw swarm topic (the samples as spy/idl_json.hpp
// writes them). Every member the bridge writes is required, so a client that validates finds a missing one.

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace swarm::view {

// The schema of `schema_name` ("foxglove.SceneUpdate", "skyswarm.ViewSummary", "swarm::GroundTruth", ...);
// throws std::invalid_argument for an unknown name.
nlohmann::json schemaOf(const std::string& schema_name);

}  // namespace swarm::view
