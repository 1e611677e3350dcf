#include "simulator/sim/world_sim.hpp"

#include <algorithm>
#include <cmath>

namespace swarm::sim {
namespace {

constexpr double kFailsafeHoverS = 1.0;       // hover this long before descending [s]
constexpr double kFailsafeDescentMps = 0.5;   // [m/s]
// A setpoint is extrapolated along its derivatives for this long at most: enough to bridge late or lost
// commands, never a dead agent's last acceleration and jerk for a long failsafe timeout (a cubic runaway).
constexpr double kMaxBridgeS = 0.5;           // [s]

}  // namespace

WorldSim::WorldSim(const Scenario& scenario)
    : scenario_(scenario),
      physics_(scenario),
      lidar_(scenario.world.lidar, physics_.space()),
      dt_(1.0 / scenario.world.control_rate_hz),
      substeps_(scenario.world.substeps()),
      ticks_per_scan_(static_cast<int>(std::lround(scenario.world.control_rate_hz / scenario.world.lidar.rate_hz))) {
  const std::size_t n = physics_.vehicleCount();
  last_command_time_.assign(n, 0.0);
  failsafe_since_.assign(n, 0.0);
  failsafe_hold_.assign(n, Eigen::Vector3d::Zero());
  extra_takeoff_.resize(n);
  armed_.assign(n, false);
  scan_seq_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) noise_.push_back(Rng::forStream(scenario.seed, 1000 + scenario.agents[i].id));
  autopilot_ = std::make_unique<control::CascadedController>(control::ControllerParams(), scenario.vehicle);
  onboard_.assign(n, control::CascadedController(control::ControllerParams(), scenario.vehicle));
  setpoint_.assign(n, std::nullopt);
}

void WorldSim::command(std::size_t index, const VehicleCommand& c) {
  const VehicleMode mode = physics_.state(index).mode;
  if (mode != VehicleMode::kLanded && mode != VehicleMode::kFlying) return;  // out of the agent's hands
  last_command_time_[index] = time();
  armed_[index] = c.armed;
  if (c.setpoint && !setpoint_[index]) onboard_[index].reset();  // a new mode: start the integral afresh
  setpoint_[index] = c.armed ? c.setpoint : std::nullopt;
  if (mode == VehicleMode::kLanded) {
    const bool spinning = c.rotor_speed[0] + c.rotor_speed[1] + c.rotor_speed[2] + c.rotor_speed[3] > 0.0;
    if (!c.armed || (!spinning && !setpoint_[index])) {
      physics_.setRotorCommand(index, {0, 0, 0, 0});
      return;
    }
    physics_.setMode(index, VehicleMode::kFlying);
  } else if (!c.armed && physics_.onGround(index)) {  // disarming is honoured on the ground only
    physics_.setMode(index, VehicleMode::kLanded);
    return;
  }
  if (!setpoint_[index]) physics_.setRotorCommand(index, c.rotor_speed);  // else trackSetpoint, every tick
}

void WorldSim::trackSetpoint(std::size_t index) {
  const VehicleCommand::Setpoint& sp = *setpoint_[index];
  // Extrapolated along its own derivatives (a delayed or lost setpoint is bridged); never backwards. Past
  // kMaxBridgeS the vehicle holds where the bridge ended, until the failsafe takes it.
  const double tau = std::clamp(time() - sp.time, 0.0, kMaxBridgeS);
  const control::Reference& r = sp.reference;
  control::Reference ref = r;
  ref.position = r.position + r.velocity * tau + r.acceleration * (tau * tau / 2) + r.jerk * (tau * tau * tau / 6);
  ref.yaw = r.yaw + r.yaw_rate * tau;
  if (time() - sp.time < kMaxBridgeS) {
    ref.velocity = r.velocity + r.acceleration * tau + r.jerk * (tau * tau / 2);
    ref.acceleration = r.acceleration + r.jerk * tau;
  } else {
    ref.velocity.setZero();
    ref.acceleration.setZero();
    ref.jerk.setZero();
    ref.yaw_rate = 0.0;
  }
  const VehicleState s = physics_.state(index);
  const control::ControlState cs{s.position, s.velocity, s.orientation, s.angular_velocity};
  physics_.setRotorCommand(index, onboard_[index].update(cs, ref, dt_).rotor_speed);
}

void WorldSim::declareLost(std::size_t index) {
  const VehicleMode mode = physics_.state(index).mode;
  if (mode == VehicleMode::kCrashed || mode == VehicleMode::kLost) return;
  // A landed vehicle stays down: its failsafe hover counts as already over.
  failsafe_since_[index] = time() - (mode == VehicleMode::kLanded ? 2.0 * kFailsafeHoverS : 0.0);
  failsafe_hold_[index] = physics_.state(index).position;
  physics_.setMode(index, VehicleMode::kLost);
}

bool WorldSim::handBack(std::size_t index) {
  const VehicleMode mode = physics_.state(index).mode;
  if (mode != VehicleMode::kFailsafe && mode != VehicleMode::kLost) return false;
  if (!physics_.onGround(index) || time() - failsafe_since_[index] <= kFailsafeHoverS) return false;
  physics_.setRotorCommand(index, {0, 0, 0, 0});
  physics_.setMode(index, VehicleMode::kLanded);
  setpoint_[index].reset();
  last_command_time_[index] = time();
  armed_[index] = false;
  extra_takeoff_[index].push_back(physics_.state(index).position.head<2>());
  return true;
}

void WorldSim::resumeAt(std::uint64_t tick, const std::vector<VehicleState>& states) {
  tick_ = tick;
  const double hover = scenario_.vehicle.hoverRotorSpeed();
  for (std::size_t i = 0; i < vehicleCount() && i < states.size(); ++i) {
    const VehicleState& s = states[i];
    const bool airborne = s.mode == VehicleMode::kFlying ||
                          ((s.mode == VehicleMode::kFailsafe || s.mode == VehicleMode::kLost) &&
                           s.position.z() > scenario_.vehicle.radius + 0.05);
    physics_.teleport(i, s.position, s.orientation.normalized(), s.velocity, airborne ? hover : 0.0);
    physics_.setMode(i, s.mode);
    last_command_time_[i] = time();
    setpoint_[i].reset();  // until the agent's first command of the resumed mission
    armed_[i] = airborne;
    failsafe_since_[i] = time() - kFailsafeHoverS;
    failsafe_hold_[i] = s.position;
    scan_seq_[i] = (tick + static_cast<std::uint64_t>(ticks_per_scan_) - 1) / static_cast<std::uint64_t>(ticks_per_scan_);
  }
}

bool WorldSim::inMission(std::size_t index) const {
  const VehicleMode m = physics_.state(index).mode;
  return m == VehicleMode::kLanded || m == VehicleMode::kFlying;
}

void WorldSim::runFailsafe(std::size_t index) {
  const VehicleState s = physics_.state(index);
  if (physics_.onGround(index) && time() - failsafe_since_[index] > kFailsafeHoverS) {
    physics_.setRotorCommand(index, {0, 0, 0, 0});  // landed: stop the rotors, stay in failsafe/lost
    return;
  }
  control::Reference ref;
  const double t = time() - failsafe_since_[index];
  ref.position = failsafe_hold_[index];
  if (t > kFailsafeHoverS) {
    const double descent = kFailsafeDescentMps * (t - kFailsafeHoverS);
    ref.position.z() = std::max(scenario_.bounds.min.z(), failsafe_hold_[index].z() - descent);
    ref.velocity.z() = -kFailsafeDescentMps;
  }
  const Eigen::Vector3d fwd = s.orientation * Eigen::Vector3d::UnitX();
  ref.yaw = std::atan2(fwd.y(), fwd.x());
  control::ControlState cs{s.position, s.velocity, s.orientation, s.angular_velocity};
  physics_.setRotorCommand(index, autopilot_->update(cs, ref, dt_).rotor_speed);
}

std::vector<ContactEpisode> WorldSim::advance() {
  const double now = time();
  for (std::size_t i = 0; i < vehicleCount(); ++i) {
    const VehicleMode mode = physics_.state(i).mode;
    if (mode == VehicleMode::kFlying && now - last_command_time_[i] >= scenario_.world.failsafe_timeout_s - 1e-9) {
      physics_.setMode(i, VehicleMode::kFailsafe);
      failsafe_since_[i] = now;
      failsafe_hold_[i] = physics_.state(i).position;
    }
    const VehicleMode m = physics_.state(i).mode;
    if (m == VehicleMode::kFailsafe || m == VehicleMode::kLost) {
      setpoint_[i].reset();
      runFailsafe(i);
    } else if (m == VehicleMode::kFlying && setpoint_[i]) {
      trackSetpoint(i);
    }
  }

  std::vector<ContactEpisode> collisions;
  const double h = dt_ / substeps_;
  for (int k = 0; k < substeps_; ++k) {
    for (const ContactEpisode& e : physics_.step(h)) {
      const std::size_t i = static_cast<std::size_t>(physics_.indexOf(e.vehicle));
      const VehicleMode mode = physics_.state(i).mode;
      if (mode == VehicleMode::kCrashed) continue;  // counted already
      if (e.kind == ContactEpisode::Kind::kGround) {
        if (mode != VehicleMode::kFlying) continue;  // resting, or a failsafe landing
        const AgentSpec& a = scenario_.agents[i];
        const Eigen::Vector2d xy = e.position.head<2>();
        const double r = scenario_.world.takeoff_zone_radius;
        if ((xy - a.start.head<2>()).norm() <= r || (xy - a.goal.head<2>()).norm() <= r) continue;
        if (std::any_of(extra_takeoff_[i].begin(), extra_takeoff_[i].end(),
                        [&](const Eigen::Vector2d& z) { return (xy - z).norm() <= r; }))
          continue;
      }
      collisions.push_back(e);
      physics_.setMode(i, VehicleMode::kCrashed);
      if (e.kind == ContactEpisode::Kind::kVehicle) {
        const int j = physics_.indexOf(e.other_vehicle);
        if (j >= 0) physics_.setMode(static_cast<std::size_t>(j), VehicleMode::kCrashed);
      }
    }
  }
  ++tick_;
  return collisions;
}

bool WorldSim::scanDue() const { return tick_ % static_cast<std::uint64_t>(ticks_per_scan_) == 0; }

void WorldSim::scan(std::size_t index, LidarScanData& out) {
  const VehicleState s = physics_.state(index);
  const Eigen::Vector3d sensor = s.position + s.orientation * Eigen::Vector3d(0, 0, scenario_.world.lidar.mount_height);
  lidar_.scan(sensor, s.orientation, physics_.vehicleGeom(index), noise_[index], out);
  out.agent_id = idOf(index);
  out.seq = ++scan_seq_[index];
  out.stamp = time();
}

}  // namespace swarm::sim
