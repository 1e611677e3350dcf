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

// A peer as this agent knows it: its last valid swarm/pose, and whether the world still counts it in.
struct PeerState {
  std::uint32_t id = 0;
  double stamp = -1.0;                                  // sim time of the pose; < 0 = never heard [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();   // [m/s]
  double position_sigma = 0.0;                          // [m]
  bool live = true;                                     // per the world's clock
  std::uint64_t seq = 0;
};

struct TickInput {
  std::uint64_t tick = 0;
  double time = 0.0;             // sim time of the tick [s]
  double dt = 0.01;              // control period [s]
  bool lockstep = true;
  bool running = false;          // false while the world waits for agents to join
  OwnState own;
  std::optional<LidarScanData> scan;  // a scan newer than any handed over before
  std::vector<PeerState> peers;       // every other agent of the scenario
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
  // `agent_ids`: every agent of the scenario (samples from other ids are rejected).
  AgentLink(const dds::DdsOptions& options, std::uint32_t agent_id, double rotor_speed_max,
            const std::vector<std::uint32_t>& agent_ids);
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

  std::uint64_t rejectedSamples() const { return rejected_; }
  std::uint32_t id() const { return id_; }

 private:
  bool convertGroundTruth(const GroundTruth& g, OwnState& out);
  bool convertScan(const LidarScan& s, LidarScanData& out);
  void takePeerPoses();
  void reject(const std::string& what);

  std::uint32_t id_;
  double rotor_speed_max_;
  Wakeup wakeup_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<Clock>> clock_;
  std::unique_ptr<dds::Reader<GroundTruth>> ground_truth_;
  std::unique_ptr<dds::Reader<LidarScan>> lidar_;
  std::unique_ptr<dds::Reader<Pose>> peer_poses_;
  std::unique_ptr<dds::Writer<ControlCommand>> control_;
  std::unique_ptr<dds::Writer<Pose>> pose_;
  std::unique_ptr<dds::Writer<Status>> status_;
  struct PeerTick {
    std::uint32_t id;
    bool live;
    std::uint64_t pose_seq;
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
  std::vector<std::uint32_t> agent_ids_;
  std::vector<PeerState> peers_;
  std::vector<PendingTick> pending_;
  std::uint64_t last_tick_ = 0;
  bool have_tick_ = false;
  std::uint64_t last_scan_seq_ = 0;
  std::uint64_t bad_ground_truth_seq_ = 0;  // the last ground-truth sample rejected, so it counts once
  std::uint64_t command_seq_ = 0, pose_seq_ = 0, status_seq_ = 0;
  std::uint32_t status_version_ = 0;
  std::uint64_t rejected_ = 0;
};

}  // namespace swarm::agent
