#include "agent/control/latency_predictor.hpp"

#include <cmath>

#include "common/math/rotor_layout.hpp"

namespace swarm::control {

LatencyPredictor::LatencyPredictor(const config::VehicleParams& vehicle) : v_(vehicle) {}

void LatencyPredictor::sent(double stamp, const std::array<double, 4>& rotor_speed) {
  if (!sent_.empty() && stamp <= sent_.back().stamp) sent_.clear();  // a new mission or a restarted clock
  sent_.push_back({stamp, rotor_speed});
  while (sent_.size() > static_cast<std::size_t>(2 * kMaxSteps)) sent_.pop_front();
}

int LatencyPredictor::steps(double state_stamp, double command_stamp, double dt) {
  if (command_stamp < 0 || !(dt > 0)) return 0;
  // One tick is the loop's own: the command answering tick k flies the step from k to k + 1.
  const long n = std::lround((state_stamp - command_stamp) / dt) - 1;
  // Longer than kMaxSteps the loop is broken rather than delayed (the world's failsafe may have flown the
  // vehicle meanwhile): the commands sent say nothing about what happened, so nothing is predicted.
  return n < 0 || n > kMaxSteps ? 0 : static_cast<int>(n);
}

// The last command sent for a tick up to `stamp` (the world holds a command until the next one arrives).
const std::array<double, 4>* LatencyPredictor::commandFor(double stamp, double dt) const {
  const std::array<double, 4>* found = nullptr;
  for (const Sent& s : sent_) {
    if (s.stamp > stamp + 0.5 * dt) break;
    found = &s.rotor_speed;
  }
  return found;
}

ControlState LatencyPredictor::predict(const ControlState& state, const std::array<double, 4>& rotor_speed,
                                       double state_stamp, double command_stamp, double dt) const {
  const int n = steps(state_stamp, command_stamp, dt);
  if (n == 0) return state;
  const Eigen::Matrix4d allocation = allocationMatrix(v_);
  const Eigen::Vector3d inertia(v_.inertia_xx, v_.inertia_yy, v_.inertia_zz);
  constexpr int kSubsteps = 4;  // the world's physics steps at 400 Hz inside a 100 Hz tick
  const double h = dt / kSubsteps;
  ControlState x = state;
  Eigen::Vector4d w(rotor_speed[0], rotor_speed[1], rotor_speed[2], rotor_speed[3]);
  for (int m = 0; m < n; ++m) {
    // Step m flies under the command that answered the tick m + 1 ticks after the one in effect at the state.
    const std::array<double, 4>* c = commandFor(command_stamp + (m + 1) * dt, dt);
    Eigen::Vector4d target = w;
    if (c != nullptr) target = Eigen::Vector4d((*c)[0], (*c)[1], (*c)[2], (*c)[3]);
    target = target.cwiseMax(0.0).cwiseMin(v_.rotor_speed_max);
    for (int k = 0; k < kSubsteps; ++k) {
      w += (target - w) * (1.0 - std::exp(-h / v_.motor_time_constant));
      const Eigen::Vector4d wrench = allocation * w.cwiseProduct(w);
      const Eigen::Matrix3d r = x.orientation.toRotationMatrix();
      const Eigen::Vector3d accel = (r * Eigen::Vector3d(0, 0, wrench[0]) - v_.linear_drag * x.velocity) / v_.mass -
                                    Eigen::Vector3d(0, 0, v_.gravity);
      const Eigen::Vector3d omega = x.angular_velocity;
      const Eigen::Vector3d torque =
          wrench.tail<3>() - omega.cross(inertia.cwiseProduct(omega)) - v_.angular_drag * omega;
      x.velocity += accel * h;
      x.position += x.velocity * h;
      x.angular_velocity += torque.cwiseQuotient(inertia) * h;
      const Eigen::Vector3d turn = x.angular_velocity * h;
      const double angle = turn.norm();
      if (angle > 1e-12) x.orientation = (x.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(angle, turn / angle)));
      x.orientation.normalize();
    }
  }
  return x;
}

}  // namespace swarm::control
