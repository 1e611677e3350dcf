#pragma once
// What agents share about their plans (swarm/path, swarm/priority, swarm/trajectory) as plain structs: the
// node layer (agent/node/agent_link) converts and validates the DDS samples into these, the planning layer
// reads and produces them. No DDS here.

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "common/math/bspline.hpp"

namespace swarm::planning {

// swarm/path: the front end's guidance polyline at flight altitude, with the priority it was planned at.
struct SharedPath {
  std::uint32_t version = 0;                 // 0 = none yet
  int priority = 0;                          // smaller = higher; ties by the smaller agent id
  double altitude = 0.0;                     // [m]
  std::vector<Eigen::Vector3d> waypoints;    // start first [m]
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  bool reaches_goal = true;
  double stamp = 0.0;                        // sim time it was published [s]
};

enum class PriorityKind { kHeartbeat, kReplanRequest, kReplanDone, kYield };

// swarm/priority: a priority announcement, a re-plan request, its answer, or a notice of yielding.
struct PriorityMessage {
  std::uint32_t from = 0;                    // the sender's agent id
  std::uint32_t version = 0;                 // the sender's sample counter on this topic
  int level = 0;                             // the sender's priority
  PriorityKind kind = PriorityKind::kHeartbeat;
  std::uint32_t target = 0;                  // whom a request / answer / yield is about (0 for heartbeats)
  std::uint32_t conflict_path_version = 0;   // request and yield: the target's path version in conflict;
                                             // answer: the new path version that serves it
  std::uint32_t escalation = 0;              // how many requests the sender sent for this conflict
  std::string reason;
  double stamp = 0.0;                        // [s]
};

// swarm/trajectory: the back end's B-spline, in absolute sim time.
struct SharedTrajectory {
  std::uint32_t version = 0;                 // 0 = none yet
  std::uint32_t path_version = 0;
  UniformBSpline spline;
  bool emergency = false;                    // braking to a hover
  double stamp = 0.0;                        // [s]
};

// A peer as this agent knows it: its last valid swarm/pose, path and trajectory, and whether the world still
// counts it in.
struct PeerState {
  std::uint32_t id = 0;
  double stamp = -1.0;                                  // sim time of the pose; < 0 = never heard [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();   // [m/s]
  double position_sigma = 0.0;                          // [m]
  bool live = true;                                     // per the world's clock
  std::uint64_t seq = 0;                                // header.seq of its newest valid swarm/pose
  int priority = 0;                                     // its latest announced priority (scenario's at first)
  SharedPath path;                                      // version 0 = none received yet
  SharedTrajectory trajectory;                          // version 0 = none received yet
};

inline const char* kindName(PriorityKind k) {
  switch (k) {
    case PriorityKind::kHeartbeat: return "heartbeat";
    case PriorityKind::kReplanRequest: return "replan_request";
    case PriorityKind::kReplanDone: return "replan_done";
    case PriorityKind::kYield: return "yield";
  }
  return "?";
}

}  // namespace swarm::planning
