#pragma once
// What the agent accepts from the wire: each received IDL sample is checked here (finite numbers, sane sizes,
// geometry that agrees with the scenario) and converted to the plain structs the core uses. No DDS here, only
// the generated IDL types, so the fuzz targets (tests/fuzz) drive exactly these functions with arbitrary CDR.
//
// Every check returns "" when the sample is usable (and fills `out`), or why it is not, for the log and the
// rejected-sample count. Who sent a sample (its agent id, the writer that owns the id) is the caller's check.

#include <cstdint>
#include <functional>
#include <string>

#include "agent/core/agent_core.hpp"
#include "agent/node/peer_samples.hpp"
#include "agent/planning/shared_data.hpp"
#include "common/types/lidar_scan.hpp"

namespace swarm {
struct Scenario;
class Clock;
class GroundTruth;
class LidarScan;
class Pose;
class Path;
class Priority;
class Trajectory;
}  // namespace swarm

namespace swarm::agent {

// Sizes and values a sample can have in this scenario.
struct SampleLimits {
  double rotor_speed_max = 0.0;  // [rad/s]; a measured rotor speed above 1.5x this is impossible
  int lidar_channels = 0;        // a scan has exactly channels * azimuth_count rays
  int lidar_azimuth_count = 0;
  std::size_t max_agents = 0;  // agents a clock may list
};
// The limits of `scenario`'s vehicle, lidar and agent count.
SampleLimits limitsOf(const Scenario& scenario);

constexpr double kMaxCoordinate = 1e6;  // [m]: anything farther is not a place in a mission

// A clock sample in itself (the tick, phase and listed versions are the caller's).
std::string checkClock(const Clock& c, const SampleLimits& limits);
std::string checkGroundTruth(const GroundTruth& g, const SampleLimits& limits, OwnState& out);
std::string checkScan(const LidarScan& s, const SampleLimits& limits, LidarScanData& out);
std::string checkPose(const Pose& p, PoseSample& out);
std::string checkPath(const Path& p, planning::SharedPath& out);
std::string checkTrajectory(const Trajectory& t, planning::SharedTrajectory& out);
// `known(id)`: whether a targeted message may name that agent.
std::string checkPriority(const Priority& m, const std::function<bool(std::uint32_t)>& known,
                          planning::PriorityMessage& out);

}  // namespace swarm::agent
