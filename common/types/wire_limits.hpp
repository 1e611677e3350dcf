#pragma once
// The largest samples the wire carries: the bounds of the IDL sequences (idl/*.idl declares the same numbers,
// and common/dds/topics.hpp checks at compile time that they agree). The scenario loader refuses a scenario
// that would need more (more agents, a lidar with more rays), so that no process ever has to send a sample
// its peers must drop; a received sample past a bound is malformed and dropped (common/dds/topics.hpp).
//
// The bounds also size the middleware's buffers: a reader keeps its history in buffers of the type's largest
// serialized size, so they are a few times what the planner and the lidar need, not arbitrary.

#include <cstddef>

namespace swarm::wire {

inline constexpr std::size_t kMaxAgents = 255;            // vehicles in a mission (swarm/clock lists each)
inline constexpr std::size_t kMaxScanRays = 32'768;       // rays of one lidar revolution (e.g. 16 x 2048, 32 x 1024)
inline constexpr std::size_t kMaxWaypoints = 4'096;       // a front-end path's vertices
inline constexpr std::size_t kMaxControlPoints = 1'024;   // a trajectory's B-spline control points
inline constexpr std::size_t kMaxObstacles = 16'384;      // a scenario's obstacles (swarm/world lists each)

}  // namespace swarm::wire
