#include "agent/mission/mission_fsm.hpp"

#include <algorithm>
#include <cmath>

#include "agent/control/min_jerk.hpp"

namespace swarm::agent {
namespace {
constexpr double kGoalSpeed = 0.3;      // slower than this at the goal counts as arrived [m/s]
constexpr double kAtStartXy = 0.5;      // a vehicle this close to its start (horizontally) takes off to it [m]
}  // namespace

const char* stateName(MissionState s) {
  switch (s) {
    case MissionState::kStarting:
      return "starting";
    case MissionState::kTakingOff:
      return "taking_off";
    case MissionState::kFlying:
      return "flying";
    case MissionState::kGoalReached:
      return "goal_reached";
    case MissionState::kLanding:
      return "landing";
    case MissionState::kLanded:
      return "landed";
    case MissionState::kEmergency:
      return "emergency";
    case MissionState::kFailed:
      return "failed";
  }
  return "unknown";
}

MissionFsm::MissionFsm(const MissionConfig& config) : cfg_(config), takeoff_point_(config.start) {}

Eigen::Vector3d MissionFsm::takeoffPoint(const Eigen::Vector3d& position) const {
  if ((position - cfg_.start).head<2>().norm() <= kAtStartXy) return cfg_.start;
  return {position.x(), position.y(), cfg_.start.z()};
}

void MissionFsm::enter(MissionState s, double time, const std::string& why, MissionOutput& out) {
  if (s == state_ && why == detail_) return;
  out.changed = out.changed || s != state_;
  state_ = s;
  detail_ = why;
  entered_at_ = time;
}

control::Reference MissionFsm::hold(const Eigen::Vector3d& p, double yaw) const {
  control::Reference r;
  r.position = p;
  r.yaw = yaw;
  return r;
}

control::Reference MissionFsm::climb(double time) const {
  control::Reference r = control::minimumJerk(ground_point_, takeoff_point_, climb_duration_, time - entered_at_);
  r.yaw = hold_yaw_;
  return r;
}

MissionOutput MissionFsm::step(const MissionInputs& in) {
  MissionOutput out;
  const bool airborne_state = state_ == MissionState::kTakingOff || state_ == MissionState::kFlying ||
                              state_ == MissionState::kGoalReached || state_ == MissionState::kEmergency ||
                              state_ == MissionState::kLanding;
  outOfHands(in, out);
  if (airborne_state && state_ != MissionState::kFailed) emergencies(in, out);
  if (!takeOff(in, out)) {
    out.detail = detail_;
    out.state = state_;
    return out;  // rotors off
  }
  follow(in, out);
  out.state = state_;
  out.detail = detail_;
  out.fly = state_ != MissionState::kStarting && state_ != MissionState::kLanded && state_ != MissionState::kFailed;
  out.armed = out.fly;
  return out;
}

void MissionFsm::outOfHands(const MissionInputs& in, MissionOutput& out) {
  // Terminal: the world took the vehicle out of our hands. Before take-off that is a vehicle still in the
  // failsafe of a previous process of this agent: wait for the world to hand it back. So is a failsafe during
  // a restarted process's take-off: the process may have started (and climbed where the vehicle stands) while
  // the world still took the previous process's last commands, before that process's failsafe began.
  const bool before_own_flight =
      state_ == MissionState::kStarting ||
      (state_ == MissionState::kTakingOff && in.previous_process && cfg_.late_failsafe_handling);
  if (in.vehicle_out && before_own_flight && !in.vehicle_crashed) {
    enter(MissionState::kStarting, in.time,
          "waiting for the world to hand the vehicle back (its failsafe holds it until it has landed)", out);
  } else if (in.vehicle_out && state_ != MissionState::kFailed) {
    enter(MissionState::kFailed, in.time, "the vehicle crashed, was lost or is in failsafe", out);
  }
}

// Emergencies, checked in every airborne state: braking to a hover, and back once clear.
void MissionFsm::emergencies(const MissionInputs& in, MissionOutput& out) {
  std::string cause;
  if (in.state_age > cfg_.localization_timeout_s) {
    cause = "lost localisation";
  } else if (in.nearest_peer < cfg_.emergency_distance) {
    cause = "a peer is too close";
  } else if (state_ == MissionState::kFlying &&
             ((in.trajectory != nullptr && !in.trajectory_safe) ||
              (in.trajectory == nullptr && in.time - entered_at_ > cfg_.trajectory_timeout_s))) {
    cause = "no safe trajectory";
  }
  if (!cause.empty()) {
    if (state_ != MissionState::kEmergency) {
      resume_ = state_ == MissionState::kTakingOff ? MissionState::kTakingOff : MissionState::kFlying;
      // Brake: hold where the vehicle can stop at a_max.
      const double v = in.velocity.norm();
      hold_point_ = in.position;
      if (v > 1e-6) hold_point_ += in.velocity * (v / (2.0 * cfg_.a_max));
      hold_yaw_ = in.yaw;
    }
    enter(MissionState::kEmergency, in.time, "braking to a hover: " + cause, out);
    clear_since_ = -1.0;
  } else if (state_ == MissionState::kEmergency) {
    if (clear_since_ < 0) clear_since_ = in.time;
    if (in.time - clear_since_ >= cfg_.emergency_clear_s) {
      enter(resume_, in.time, "emergency cleared", out);
      if (resume_ == MissionState::kTakingOff) ground_point_ = in.position;
    }
  }
}

// Starting and taking off: the climb to the start altitude. False while the vehicle stays on the ground.
bool MissionFsm::takeOff(const MissionInputs& in, MissionOutput& out) {
  switch (state_) {
    case MissionState::kStarting:
      if (in.world_running && !in.vehicle_out) {
        ground_point_ = in.position;
        takeoff_point_ = takeoffPoint(in.position);
        hold_yaw_ = in.yaw;
        const double climb =
            std::abs(takeoff_point_.z() - in.position.z()) + (takeoff_point_ - in.position).head<2>().norm();
        climb_duration_ = std::max(2.0, 1.875 * climb / (0.5 * cfg_.v_max));
        enter(MissionState::kTakingOff, in.time,
              takeoff_point_ == cfg_.start ? "climbing to the start altitude"
                                           : "climbing to the start altitude where the vehicle stands",
              out);
      } else {
        return false;  // rotors off
      }
      [[fallthrough]];
    case MissionState::kTakingOff:
      out.reference = climb(in.time + in.reference_lead);
      if (in.time - entered_at_ >= climb_duration_ && (in.position - takeoff_point_).norm() < 0.15) {
        flying_since_ = flying_since_ < 0 ? in.time : flying_since_;
        enter(MissionState::kFlying, in.time, "following the trajectory", out);
      }
      break;
    default:
      break;
  }
  return true;
}

// The flight and after it: following the trajectory, holding at the goal, landing, holding in an emergency.
void MissionFsm::follow(const MissionInputs& in, MissionOutput& out) {
  switch (state_) {
    case MissionState::kFlying:
      if (in.trajectory != nullptr) {
        const double at = in.time + in.reference_lead;
        out.reference.position = in.trajectory->evaluate(at, 0);
        out.reference.velocity = in.trajectory->evaluate(at, 1);
        out.reference.acceleration = in.trajectory->evaluate(at, 2);
        out.reference.jerk = in.trajectory->evaluate(at, 3);
        out.reference.yaw = hold_yaw_;
      } else {
        out.reference = hold(takeoff_point_, hold_yaw_);  // waiting for the first trajectory
      }
      // At the goal: within tolerance, and the trajectory is over or (receding horizon: it always reaches
      // ahead) itself comes to rest at the goal while the vehicle has slowed down.
      if ((in.position - cfg_.goal).norm() <= cfg_.goal_tolerance &&
          (in.trajectory == nullptr || in.time >= in.trajectory->endTime() ||
           ((in.trajectory->evaluate(in.trajectory->endTime()) - cfg_.goal).norm() <= 0.5 * cfg_.goal_tolerance &&
            in.velocity.norm() < kGoalSpeed))) {
        enter(MissionState::kGoalReached, in.time, "holding at the goal", out);
      }
      break;
    case MissionState::kGoalReached:
      out.reference = hold(cfg_.goal, hold_yaw_);
      if (cfg_.land_at_goal && in.time - entered_at_ > 1.0) {
        enter(MissionState::kLanding, in.time, "landing at the goal", out);
        hold_point_ = cfg_.goal;
      }
      break;
    case MissionState::kLanding: {
      const double descent = 0.5 * cfg_.v_max * (in.time - entered_at_);
      out.reference =
          hold(Eigen::Vector3d(cfg_.goal.x(), cfg_.goal.y(), std::max(cfg_.ground_z - 0.1, cfg_.goal.z() - descent)),
               hold_yaw_);
      out.reference.velocity.z() = out.reference.position.z() > cfg_.ground_z ? -0.5 * cfg_.v_max : 0.0;
      if (in.on_ground && in.time - entered_at_ > 1.0) enter(MissionState::kLanded, in.time, "landed", out);
      break;
    }
    case MissionState::kEmergency:
      out.reference = hold(hold_point_, hold_yaw_);
      break;
    default:
      break;
  }
}

}  // namespace swarm::agent
