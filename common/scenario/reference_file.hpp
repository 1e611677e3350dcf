#pragma once
// A given trajectory for the agent to fly instead of planning (tests, replays): a JSON file
//   {"order": 6, "knot_interval_s": 0.5, "start_offset_s": 0.0, "control_points": [[x, y, z], ...]}
// whose time origin is the moment the agent starts FLYING (after its take-off).

#include <string>

#include "common/math/bspline.hpp"

namespace swarm {

// Reads and validates the file; throws std::runtime_error naming the file, the field and the reason.
// The returned spline starts at start_offset_s (relative time).
UniformBSpline loadReferenceFile(const std::string& path);

// The same spline with its time origin moved to `origin` [s of sim time].
UniformBSpline shifted(const UniformBSpline& s, double origin);

}  // namespace swarm
