#pragma once
// One agent's tick as a library, with no DDS: `AgentCore::step(TickInput) -> TickOutput`. It holds the
// agent's perception, planning pipeline, mission state machine and controller, and at every control tick
//   1. estimates the own state (the world's ground truth with optional, seeded position noise),
//   2. integrates a new scan into the maps,
//   3. runs the planner (front end and back end at their rates and triggers),
//   4. steps the mission state machine, which decides what the controller tracks,
//   5. runs the controller,
// and returns everything the agent shares: its command, pose, path, priority messages, trajectory and status.
// The DDS node (agent/node/agent_link) fills TickInput from the samples the lockstep barrier selected and
// publishes TickOutput; a test or a replay can feed it recorded inputs instead. The same sequence of inputs
// gives the same outputs: nothing here reads a wall clock to decide anything (CPU timings are measured for
// the status, never acted on), and the noise is drawn from a generator seeded by (scenario seed, id, tick).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/control/controller.hpp"
#include "agent/control/latency_predictor.hpp"
#include "agent/mapping/grid2d.hpp"
#include "agent/mapping/perception.hpp"
#include "agent/mission/mission_fsm.hpp"
#include "agent/planning/agent_planner.hpp"
#include "agent/planning/shared_data.hpp"
#include "common/core/timing_stats.hpp"
#include "common/math/bspline.hpp"
#include "common/scenario/scenario.hpp"
#include "common/types/lidar_scan.hpp"
#include "common/types/vehicle_mode.hpp"

namespace swarm::agent {

// The own vehicle's state as the world reported it (the agent's localisation, docs/design.md).
struct OwnState {
  double stamp = 0.0;                                               // [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               // world [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();               // world [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();           // world [m/s^2]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();       // body [rad/s]
  std::array<double, 4> rotor_speed{};                              // actual, after motor lag [rad/s]
  double command_stamp = -1.0;  // stamp of the command in effect for this state (-1: none yet)
  VehicleMode condition = VehicleMode::kLanded;
};

using planning::PeerState;

// Everything one tick depends on. In lockstep these are exactly the samples the world's clock listed for
// the tick (see agent/node/peer_samples.hpp), so two runs feed identical inputs.
struct TickInput {
  std::uint64_t tick = 0;
  double time = 0.0;  // sim time of the tick [s]
  double dt = 0.01;   // control period [s]
  bool lockstep = true;
  bool running = false;  // false while the world waits for agents to join
  OwnState own;
  std::optional<LidarScanData> scan;                         // a scan newer than any handed over before
  std::vector<PeerState> peers;                              // every other agent of the scenario, in scenario order
  std::vector<planning::PriorityMessage> priority_messages;  // swarm/priority samples since the last tick
  // A restarted agent's plans must read as newer than what its previous process shared: the planner numbers
  // its paths and trajectories after these (0 for a first start).
  struct Versions {
    std::uint32_t path_version = 0, trajectory_version = 0;
  } continue_after;
};

// What the agent publishes about itself in swarm/status.
struct StatusReport {
  int state = 0;  // swarm::AgentState value (same order as MissionState)
  bool goal_reached = false;
  double distance_to_goal = 0.0;  // [m]
  std::string detail;
  std::uint64_t replans = 0;
  TimingStats mapping, frontend, backend, control;  // CPU time per scan / replan / tick [ms]
  std::vector<std::uint32_t> peers_down;            // the peers counted out, ascending
  std::vector<std::uint32_t> peers_off_trajectory;  // the live peers kept clear of where they are, ascending
};

struct TickOutput {
  std::array<double, 4> rotor_speed{};  // the command [rad/s]
  // With setpoint commands (AgentCore::commandMode), while flying: the reference at the tick's time,
  // for the controller next to the vehicle, instead of rotor speeds (which are then zero).
  std::optional<control::Reference> setpoint;
  bool armed = false;
  OwnState estimate;                                     // the own pose estimate
  bool share_pose = true;                                // ... to share on swarm/pose this tick (pose_rate_hz)
  double position_sigma = 0.0;                           // its 1-sigma position uncertainty [m]
  std::optional<planning::SharedPath> path;              // a new path (swarm/path)
  std::vector<planning::PriorityMessage> messages;       // swarm/priority
  std::optional<planning::SharedTrajectory> trajectory;  // a new trajectory (swarm/trajectory)
  std::optional<StatusReport> status;                    // due (1 Hz, or on a change) on swarm/status
};

class AgentCore {
 public:
  // `reference`: fly this B-spline (time from the start of FLYING) instead of the back end's.
  AgentCore(const Scenario& scenario, std::uint32_t id, std::optional<UniformBSpline> reference = std::nullopt);

  TickOutput step(const TickInput& in);
  // What the agent commands (swarm-agent --command; before the first step). With setpoints the vehicle's own
  // controller, in the world, closes the loops, so that a link or a host that loses or delays samples does not.
  enum class CommandMode {
    kAuto,         // rotor speeds in lockstep (the paper's set-up), setpoints in realtime
    kRotorSpeeds,  // the agent's controller closes every loop over DDS, in either clock
    kSetpoints,
  };
  // The mode by its command-line and recording-metadata name ("auto" or "", "rotor-speeds", "setpoints");
  // nothing for another name.
  static std::optional<CommandMode> commandModeNamed(const std::string& name);
  void commandMode(CommandMode mode) { command_mode_ = mode; }
  // Keep the planner's internals (the front end's search trees) for a plot of one tick; before the first step.
  void keepPlannerInternals(bool on) { keep_internals_ = on; }

  std::uint32_t id() const { return id_; }
  MissionState state() const { return fsm_.state(); }
  const mapping::Perception& perception() const { return perception_; }
  // Null until the first running tick (the planner's budgets depend on the clock mode).
  const planning::AgentPlanner* planner() const { return planner_.get(); }

  // Writes the 3-D map (OctoMap .bt) and the 2-D grid (PNG, with the flown path) into `dir`; throws on failure.
  void saveMaps(const std::string& dir);
  // The end-of-run summary (mapping, planning and control statistics) for the log.
  std::vector<std::string> summary() const;

 private:
  // The parts of a tick, in the order step() runs them.
  OwnState estimate(const TickInput& in) const;
  MissionInputs missionInputs(const TickInput& in, const OwnState& est) const;
  double perceive(const TickInput& in, const OwnState& est, MissionInputs& mi);
  void makePlanner(const TickInput& in);
  planning::PlanningOutput planStep(const TickInput& in, const OwnState& est);
  MissionOutput command(const TickInput& in, const OwnState& est, MissionInputs& mi, TickOutput& out);
  std::optional<StatusReport> statusDue(const TickInput& in, const OwnState& est, const MissionOutput& mo);

  Scenario scenario_;
  std::uint32_t id_;
  AgentSpec me_;
  std::optional<UniformBSpline> reference_;
  mapping::Perception perception_;
  MissionConfig mission_config_;
  MissionFsm fsm_;
  control::CascadedController controller_;
  control::LatencyPredictor predictor_;  // realtime: the state when the command will apply
  std::unique_ptr<planning::AgentPlanner> planner_;
  std::optional<UniformBSpline> trajectory_;  // what the state machine hands the controller
  bool trajectory_safe_ = true;
  CommandMode command_mode_ = CommandMode::kAuto;
  bool keep_internals_ = false;
  bool setpoints_ = false;  // this tick's command is a setpoint (from command_mode_ and the clock)
  std::string last_planner_detail_;
  std::vector<std::uint32_t> last_peers_down_, last_peers_off_;  // in the last status
  double last_status_ = -1e9;
  std::vector<mapping::GlobalGrid2D::Mark> flown_;  // for the grid's picture
  TimingStats mapping_ms_, frontend_ms_, backend_ms_, control_ms_;
};

}  // namespace swarm::agent
