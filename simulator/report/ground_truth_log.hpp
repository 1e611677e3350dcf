#pragma once
// The world's ground-truth log, ground_truth.csv: one row per vehicle per control tick,
//   t,id,x,y,z,vx,vy,vz,qw,qx,qy,qz,mode
// with every number printed so that it reads back to the same double (%.17g). The world writes it as it flies
// and flushes it every tick; `swarm-world --resume` reads it back to continue a mission whose world process
// died (docs/design.md, "A restarted world").

#include <cstdio>
#include <cstdint>
#include <string>
#include <vector>

#include "common/scenario/scenario.hpp"
#include "simulator/physics/physics_world.hpp"

namespace swarm::sim {

void writeGroundTruthHeader(std::FILE* out);
void writeGroundTruthRow(std::FILE* out, double t, const VehicleState& s);

struct LoggedTick {
  std::uint64_t tick = 0;
  double t = 0.0;                    // [s]
  std::vector<VehicleState> states;  // in scenario order
};

struct GroundTruthLog {
  std::vector<LoggedTick> ticks;  // the complete ticks, in order
  std::uint64_t complete_bytes = 0;  // the file's length up to the end of the last complete tick
};

// Reads the log a world wrote for `scenario`. The rows after the last tick that has every vehicle (a world
// killed while writing) are left out. Throws std::invalid_argument naming the file and line for anything
// else: a missing file, a wrong header, a malformed row, an id or a tick out of order, a tick that is not a
// multiple of the control period.
GroundTruthLog readGroundTruthLog(const std::string& path, const Scenario& scenario);

}  // namespace swarm::sim
