#pragma once
// What the world shares, as the IDL samples it writes, with no DDS: a tick's ground truth, the scans cast for
// it and the clock that lists them, and collision events, converted from the core and numbered (sequence
// numbers per topic). The DDS node writes these samples; an in-process mission hands them to the agents'
// barriers, so both see exactly the same bytes.

#include <cstdint>
#include <vector>

#include "idl/world.h"
#include "simulator/core/world_core.hpp"

namespace swarm::sim {

struct TickSamples {
  Clock clock;
  std::vector<GroundTruth> ground_truth;  // by vehicle index
  std::vector<const LidarScan*> scans;    // the scans to send with this tick (kept by WorldSamples)
};

class WorldSamples {
 public:
  // `realtime_factor` is listed in a realtime clock (sim seconds per wall second).
  WorldSamples(bool lockstep, double realtime_factor) : lockstep_(lockstep), realtime_factor_(realtime_factor) {}

  // The current tick of `core`: every vehicle's ground truth, the scans cast since the last call (while
  // waiting for agents: every vehicle's last scan again, for late joiners), then the clock that lists them.
  const TickSamples& tick(WorldCore& core, MissionPhase phase);
  CollisionEvent collision(const ContactEpisode& e, double t);

 private:
  bool lockstep_;
  double realtime_factor_;
  TickSamples out_;
  std::vector<LidarScan> scans_;  // by vehicle index, the last cast
  std::uint64_t clock_seq_ = 0, ground_truth_seq_ = 0, collision_seq_ = 0;
};

}  // namespace swarm::sim
