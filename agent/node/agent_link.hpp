#pragma once
// An agent's DDS boundary (the only DDS-aware layer of agent/): converts samples to plain structs after
// validating them (finite numbers, sane sizes, the right agent id, newer sequence), hands them to the
// process loop, and publishes what the loop produces. It also implements the agent's side of the lockstep
// barrier: a tick is handed over only once everything the world listed for it has arrived.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/core/timing_stats.hpp"
#include "common/core/wakeup.hpp"
#include "common/dds/options.hpp"
#include "agent/planning/shared_data.hpp"
#include "common/types/lidar_scan.hpp"

namespace swarm::dds {
class Participant;
template <class T>
class Reader;
template <class T>
class Writer;
}  // namespace swarm::dds

namespace swarm {
class Clock;
class GroundTruth;
class LidarScan;
class ControlCommand;
class Pose;
class Status;
class Path;
class Priority;
class Trajectory;
struct Scenario;
}  // namespace swarm

namespace swarm::agent {

enum class VehicleCondition { kLanded, kFlying, kFailsafe, kCrashed, kLost };

// The own vehicle's state as the world reported it (the agent's localisation, DESIGN.md).
struct OwnState {
  double stamp = 0.0;                                           // [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();           // world [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();           // world [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();       // world [m/s^2]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();   // body [rad/s]
  VehicleCondition condition = VehicleCondition::kLanded;
};

using planning::PeerState;

struct TickInput {
  std::uint64_t tick = 0;
  double time = 0.0;             // sim time of the tick [s]
  double dt = 0.01;              // control period [s]
  bool lockstep = true;
  bool running = false;          // false while the world waits for agents to join
  OwnState own;
  std::optional<LidarScanData> scan;  // a scan newer than any handed over before
  std::vector<PeerState> peers;       // every other agent of the scenario
  std::vector<planning::PriorityMessage> priority_messages;  // swarm/priority samples since the last tick
};

enum class TickStatus { kTick, kEnded, kTimeout };

// What the agent publishes about itself in swarm/status (stage timings are summarised by the caller).
struct StatusReport {
  int state = 0;                 // swarm::AgentState value
  bool goal_reached = false;
  double distance_to_goal = 0.0; // [m]
  std::string detail;
  std::uint64_t replans = 0;
  TimingStats mapping, frontend, backend, control;
};

class AgentLink {
 public:
  // Every agent of the scenario with its initial priority (samples from other ids are rejected).
  struct Member {
    std::uint32_t id;
    int priority;
  };
  AgentLink(const dds::DdsOptions& options, std::uint32_t agent_id, double rotor_speed_max,
            const std::vector<Member>& members);
  static std::vector<Member> membersOf(const Scenario& scenario);
  ~AgentLink();
  AgentLink(const AgentLink&) = delete;
  AgentLink& operator=(const AgentLink&) = delete;

  // Waits for the next tick to act on (lockstep: the next one in order; realtime: the newest) and for the
  // samples its barrier lists. kEnded once the world says the mission is over.
  TickStatus waitTick(std::chrono::milliseconds timeout, TickInput& out);

  // The command answering `tick`; rotor speeds are clamped to [0, rotor_speed_max] before they leave.
  void sendCommand(const TickInput& tick, const std::array<double, 4>& rotor_speed, bool armed);
  // The own pose estimate for peers.
  void publishPose(double stamp, const OwnState& estimate, double position_sigma);
  void publishStatus(double stamp, const StatusReport& status);
  // The own plans for peers, announced in the next command so peers wait for them in lockstep. Paths and
  // trajectories carry the planner's version (it must increase); priority samples are numbered here.
  // Return the version sent, or 0 when the middleware refused the sample (then it is not announced).
  std::uint32_t publishPath(double stamp, const planning::SharedPath& path);
  std::uint32_t publishPriority(double stamp, const planning::PriorityMessage& message);
  std::uint32_t publishTrajectory(double stamp, const planning::SharedTrajectory& trajectory);

  std::uint64_t rejectedSamples() const { return rejected_; }
  std::uint32_t id() const { return id_; }

 private:
  bool convertGroundTruth(const GroundTruth& g, OwnState& out);
  bool convertScan(const LidarScan& s, LidarScanData& out);
  void takePeerPoses();
  void takePeerPlans();
  void delivered(std::uint32_t& seen, std::uint32_t accepted, std::uint32_t version, bool ok);
  // The peer a sample is from; null for our own and (rejected, counted) for a stranger.
  PeerState* sender(std::uint32_t id, const char* topic);
  PeerState* peer(std::uint32_t id);
  void reject(const std::string& what);
  std::uint32_t unsent(const char* topic, std::uint32_t& announced, std::uint32_t previous);

  std::uint32_t id_;
  double rotor_speed_max_;
  Wakeup wakeup_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<Clock>> clock_;
  std::unique_ptr<dds::Reader<GroundTruth>> ground_truth_;
  std::unique_ptr<dds::Reader<LidarScan>> lidar_;
  std::unique_ptr<dds::Reader<Pose>> peer_poses_;
  std::unique_ptr<dds::Reader<Path>> peer_paths_;
  std::unique_ptr<dds::Reader<Priority>> peer_priorities_;
  std::unique_ptr<dds::Reader<Trajectory>> peer_trajectories_;
  std::unique_ptr<dds::Writer<ControlCommand>> control_;
  std::unique_ptr<dds::Writer<Pose>> pose_;
  std::unique_ptr<dds::Writer<Status>> status_;
  std::unique_ptr<dds::Writer<Path>> path_;
  std::unique_ptr<dds::Writer<Priority>> priority_;
  std::unique_ptr<dds::Writer<Trajectory>> trajectory_;
  struct PeerTick {
    std::uint32_t id;
    bool live;
    std::uint64_t pose_seq;
    std::uint32_t path_version, trajectory_version, priority_version;
  };
  struct PendingTick {
    std::uint64_t tick;
    double stamp;
    double dt;
    bool lockstep;
    int phase;                 // swarm::MissionPhase
    std::uint64_t scan_seq;    // own scan listed for this tick
    std::vector<PeerTick> peers;
  };
  std::vector<PeerState> peers_;
  // Per peer (same order as peers_): the version of each plan topic delivered for the barrier (see
  // delivered()); the accepted path and trajectory versions are in PeerState.
  struct Seen {
    std::uint32_t path = 0, trajectory = 0, priority = 0;
    std::uint32_t priority_accepted = 0;
  };
  std::vector<Seen> seen_;
  std::vector<planning::PriorityMessage> messages_;  // received, not yet handed over
  std::vector<PendingTick> pending_;
  std::uint64_t last_tick_ = 0;
  bool have_tick_ = false;
  std::uint64_t last_scan_seq_ = 0;
  std::uint64_t bad_ground_truth_seq_ = 0;  // the last ground-truth sample rejected, so it counts once
  std::uint64_t command_seq_ = 0, pose_seq_ = 0, status_seq_ = 0, path_seq_ = 0, priority_seq_ = 0, trajectory_seq_ = 0;
  std::uint32_t status_version_ = 0, path_version_ = 0, priority_version_ = 0, trajectory_version_ = 0;
  std::uint64_t rejected_ = 0;
};

}  // namespace swarm::agent
