#pragma once
// The agent's mission state machine (plain logic, no DDS, no clock of its own): what to fly at each tick.
//   STARTING --world running--> TAKING_OFF --at start altitude--> FLYING --at goal--> GOAL_REACHED
//   GOAL_REACHED --(land_at_goal)--> LANDING --on the ground--> LANDED
//   any flying state --no safe trajectory | lost localisation | peer too close--> EMERGENCY (brake to a hover)
//   (FLYING waits in a hover up to trajectory_timeout_s for the planner's first trajectory)
//   EMERGENCY --condition clear for emergency_clear_s--> FLYING
//   any state --vehicle crashed / lost / in failsafe--> FAILED (STARTING waits instead while the world's
//   failsafe holds the vehicle: a restarted agent gets it back once it has landed, and takes off from there)
// The process loop calls the planner and hands its trajectory in; the state machine only decides.

#include <Eigen/Core>

#include <string>

#include "common/control/controller.hpp"
#include "common/math/bspline.hpp"

namespace swarm::agent {

enum class MissionState { kStarting, kTakingOff, kFlying, kGoalReached, kLanding, kLanded, kEmergency, kFailed };

const char* stateName(MissionState s);

struct MissionConfig {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  // the take-off climbs to here [m]
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();   // [m]
  double ground_z = 0.0;                            // the vehicle's centre height when landed [m]
  double goal_tolerance = 0.5;                      // [m]
  double v_max = 1.5;                               // [m/s]
  double a_max = 3.0;                               // [m/s^2]
  double emergency_distance = 0.6;                  // a peer closer than this (centre to centre) is an emergency [m]
  double emergency_clear_s = 1.0;                   // the emergency's cause must be gone this long before flying on [s]
  double localization_timeout_s = 0.2;              // own state older than this is lost localisation [s]
  double trajectory_timeout_s = 1.0;                // FLYING without any trajectory this long is an emergency [s]
  bool land_at_goal = false;
  bool late_failsafe_handling = true;  // planner.late_failsafe_handling (test-only): false fails a restarted
                                       // process whose take-off a previous process's failsafe interrupts
};

struct MissionInputs {
  double time = 0.0;  // sim time [s]
  bool world_running = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // own estimate [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s]
  double yaw = 0.0;                                    // [rad]
  double state_age = 0.0;                              // sim time since the own state was measured [s]
  bool vehicle_out = false;                            // the world says crashed, lost or failsafe
  bool vehicle_crashed = false;                        // ... crashed (it never comes back)
  // This process continues after a previous process of the agent (a restart): until the world hands the
  // vehicle back, the previous process's commands or the failsafe fly it, whatever this one sends.
  bool previous_process = false;
  bool on_ground = false;
  const UniformBSpline* trajectory = nullptr;  // what the planner wants flown (absolute times)
  bool trajectory_safe = true;                 // the planner found it collision-free
  double nearest_peer = 1e9;                   // centre distance to the closest peer [m]
  // How much later than `time` the command of this tick takes effect (realtime over a network: the loop delay
  // beyond its own tick, agent/control/latency_predictor.hpp); the reference is taken at that moment [s].
  double reference_lead = 0.0;
};

struct MissionOutput {
  MissionState state = MissionState::kStarting;
  control::Reference reference;
  bool armed = false;
  bool fly = false;      // run the controller (false: rotors off)
  bool changed = false;  // the state changed at this tick
  std::string detail;    // why the state is what it is
};

class MissionFsm {
 public:
  explicit MissionFsm(const MissionConfig& config);

  MissionOutput step(const MissionInputs& in);
  MissionState state() const { return state_; }
  // Sim time at which FLYING was first entered (the planner's / reference's time origin); < 0 before.
  double flyingSince() const { return flying_since_; }

 private:
  // The parts of a step, in order: the world taking the vehicle out of our hands, emergencies, the take-off
  // (false while the vehicle stays on the ground), then the flight and after it.
  void outOfHands(const MissionInputs& in, MissionOutput& out);
  void emergencies(const MissionInputs& in, MissionOutput& out);
  bool takeOff(const MissionInputs& in, MissionOutput& out);
  void follow(const MissionInputs& in, MissionOutput& out);
  void enter(MissionState s, double time, const std::string& why, MissionOutput& out);
  control::Reference hold(const Eigen::Vector3d& p, double yaw) const;
  control::Reference climb(double time) const;
  // Where the take-off climbs to: the start, or, for a vehicle that is not standing at its start (handed back
  // after a failsafe landing), the start altitude straight above it.
  Eigen::Vector3d takeoffPoint(const Eigen::Vector3d& position) const;

  MissionConfig cfg_;
  MissionState state_ = MissionState::kStarting;
  std::string detail_ = "waiting for the world to start";
  double entered_at_ = 0.0;
  double flying_since_ = -1.0;
  Eigen::Vector3d ground_point_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d takeoff_point_ = Eigen::Vector3d::Zero();
  double climb_duration_ = 1.0;
  Eigen::Vector3d hold_point_ = Eigen::Vector3d::Zero();
  double hold_yaw_ = 0.0;
  double clear_since_ = -1.0;
  MissionState resume_ = MissionState::kFlying;
};

}  // namespace swarm::agent
