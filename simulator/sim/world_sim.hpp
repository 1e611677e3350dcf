#pragma once
// The simulated world for one mission, one control tick at a time: physics substeps, vehicle modes
// (landed / flying / failsafe / crashed / lost), the collision rules, the failsafe autopilot, and lidar
// scheduling. No DDS and no wall clock: the node decides when to advance (lockstep or realtime).

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "common/control/controller.hpp"
#include "common/core/random.hpp"
#include "common/scenario/scenario.hpp"
#include "common/types/lidar_scan.hpp"
#include "simulator/physics/physics_world.hpp"
#include "simulator/sensors/lidar.hpp"

namespace swarm::sim {

struct VehicleCommand {
  std::array<double, 4> rotor_speed{};  // [rad/s], already validated
  bool armed = true;
  // Instead of rotor speeds: a reference point for the controller next to the vehicle (COMMAND_SETPOINT).
  struct Setpoint {
    double time = 0.0;  // the sim time it is for [s]
    control::Reference reference;
  };
  std::optional<Setpoint> setpoint;
};

class WorldSim {
 public:
  explicit WorldSim(const Scenario& scenario);

  const Scenario& scenario() const { return scenario_; }
  std::uint64_t tick() const { return tick_; }
  double time() const { return static_cast<double>(tick_) * dt_; }  // sim time of the current tick [s]
  double dt() const { return dt_; }                                   // control period [s]
  std::size_t vehicleCount() const { return physics_.vehicleCount(); }
  int indexOf(std::uint32_t id) const { return physics_.indexOf(id); }
  std::uint32_t idOf(std::size_t index) const { return scenario_.agents[index].id; }

  // The command for the current tick (the latest one holds until replaced).
  void command(std::size_t index, const VehicleCommand& command);
  // Its agent stopped answering: failsafe behaviour, out of the mission.
  void declareLost(std::size_t index);
  // A new process of its agent (a restart) takes the vehicle back: only once the failsafe has landed it (not
  // crashed, on the ground, rotors stopped). It is then landed and in the mission again, and where it stands
  // counts as its take-off zone. False (nothing changes) before that.
  bool handBack(std::size_t index);

  // Continues a mission from a logged tick (swarm-world --resume): the clock at `tick`, every vehicle in the
  // logged state and mode (airborne ones with hover rotor speeds and no rotation rate, which the log does not
  // keep), a failsafe descending from where it is, commands counted from now, scans numbered on.
  void resumeAt(std::uint64_t tick, const std::vector<VehicleState>& states);

  // Advances one control tick. Returns the contact episodes that count as collisions (ground contact
  // inside a take-off/landing zone or during a failsafe landing does not); a vehicle that collides is
  // crashed and out of the mission.
  std::vector<ContactEpisode> advance();

  VehicleState state(std::size_t index) const { return physics_.state(index); }
  // Still part of the mission: not crashed, lost or in failsafe.
  bool inMission(std::size_t index) const;

  // True when the current tick is a lidar tick (every control_rate / lidar_rate ticks, from tick 0).
  bool scanDue() const;
  // One revolution of vehicle `index`'s lidar at the current state.
  void scan(std::size_t index, LidarScanData& out);

  PhysicsWorld& physics() { return physics_; }

 private:
  void runFailsafe(std::size_t index);
  // COMMAND_SETPOINT: the onboard controller's rotor speeds for this tick, from the setpoint extrapolated with
  // its derivatives to now.
  void trackSetpoint(std::size_t index);

  const Scenario& scenario_;
  PhysicsWorld physics_;
  Lidar lidar_;
  double dt_;
  int substeps_;
  int ticks_per_scan_;
  std::uint64_t tick_ = 0;
  std::vector<double> last_command_time_;
  std::vector<double> failsafe_since_;
  std::vector<Eigen::Vector3d> failsafe_hold_;
  std::vector<std::vector<Eigen::Vector2d>> extra_takeoff_;  // where handed-back vehicles took off again
  std::vector<bool> armed_;
  std::vector<std::uint64_t> scan_seq_;
  std::vector<Rng> noise_;
  std::unique_ptr<control::CascadedController> autopilot_;
  // The controllers next to the vehicles (COMMAND_SETPOINT), one each, and the setpoint each tracks.
  std::vector<control::CascadedController> onboard_;
  std::vector<std::optional<VehicleCommand::Setpoint>> setpoint_;
};

}  // namespace swarm::sim
