#include "common/control/controller.hpp"

#include <algorithm>
#include <cmath>

#include "common/config/fields.hpp"
#include "common/math/rotor_layout.hpp"

namespace swarm::control {
namespace {

Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

double span(const Eigen::Vector4d& u) { return u.maxCoeff() - u.minCoeff(); }

}  // namespace

MixResult mix(const config::VehicleParams& vehicle, double thrust, const Eigen::Vector3d& torque) {
  const Eigen::Matrix4d inv = allocationMatrix(vehicle).inverse();
  const double cap = vehicle.rotor_speed_max * vehicle.rotor_speed_max;  // limit on w^2
  MixResult r;
  Eigen::Vector4d u_rp = inv * Eigen::Vector4d(0, torque.x(), torque.y(), 0);
  const Eigen::Vector4d u_yaw = inv * Eigen::Vector4d(0, 0, 0, torque.z());
  const Eigen::Vector4d u_thrust = inv * Eigen::Vector4d(1, 0, 0, 0);  // per newton, equal on every rotor
  double yaw_share = 1.0;
  if (span(u_rp) > cap) {  // even roll/pitch alone cannot be met: scale them, no yaw
    u_rp *= cap / span(u_rp);
    yaw_share = 0.0;
    r.saturated = true;
  } else if (span(u_rp + u_yaw) > cap) {  // give up yaw until it fits
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 30; ++i) {
      const double mid = 0.5 * (lo + hi);
      (span(u_rp + mid * u_yaw) <= cap ? lo : hi) = mid;
    }
    yaw_share = lo;
    r.saturated = true;
  }
  const Eigen::Vector4d u_att = u_rp + yaw_share * u_yaw;
  // Collective: the requested thrust, shifted just enough to keep every rotor within [0, cap].
  const double per_newton = u_thrust[0];
  double c = thrust * per_newton;
  const double c_min = -u_att.minCoeff();
  const double c_max = cap - u_att.maxCoeff();
  if (c < c_min || c > c_max) r.saturated = true;
  c = std::clamp(c, c_min, std::max(c_min, c_max));
  const Eigen::Vector4d u = (u_att + Eigen::Vector4d::Constant(c)).cwiseMax(0.0).cwiseMin(cap);
  for (int i = 0; i < 4; ++i) r.rotor_speed[i] = std::sqrt(u[i]);
  const Eigen::Vector4d wrench = allocationMatrix(vehicle) * u;
  r.thrust = wrench[0];
  r.torque = wrench.tail<3>();
  return r;
}

CascadedController::CascadedController(const ControllerParams& params, const config::VehicleParams& vehicle)
    : p_(params), vehicle_(vehicle) {
  inertia_ = Eigen::Vector3d(vehicle.inertia_xx, vehicle.inertia_yy, vehicle.inertia_zz).asDiagonal();
}

ControlOutput CascadedController::update(const ControlState& s, const Reference& ref, double dt) {
  ControlOutput out;
  // Position / velocity loop with feed-forward acceleration.
  const Eigen::Vector3d ep = ref.position - s.position;
  const Eigen::Vector3d ev = ref.velocity - s.velocity;
  if (ep.norm() < p_.integral_zone) integral_ += ep * dt;
  const Eigen::Vector3d ki(p_.ki_xy, p_.ki_xy, p_.ki_z);
  Eigen::Vector3d i_term = ki.cwiseProduct(integral_);
  if (i_term.norm() > p_.integral_limit) {  // anti-windup: hold the integral at the limit
    i_term *= p_.integral_limit / i_term.norm();
    for (int k = 0; k < 3; ++k) integral_[k] = ki[k] > 0 ? i_term[k] / ki[k] : 0.0;
  }
  // Feed-forward: the reference's acceleration plus what the vehicle's linear drag will take at its velocity.
  Eigen::Vector3d a_cmd = ref.acceleration + (vehicle_.linear_drag / vehicle_.mass) * ref.velocity + i_term;
  a_cmd.x() += p_.kp_xy * ep.x() + p_.kv_xy * ev.x();
  a_cmd.y() += p_.kp_xy * ep.y() + p_.kv_xy * ev.y();
  a_cmd.z() += p_.kp_z * ep.z() + p_.kv_z * ev.z();
  if (a_cmd.norm() > p_.max_acceleration) a_cmd *= p_.max_acceleration / a_cmd.norm();
  out.acceleration_command = a_cmd;

  // Thrust vector, tilt-limited (keeping the vertical component, shortening the horizontal one).
  const double m = vehicle_.mass;
  Eigen::Vector3d f = m * (a_cmd + Eigen::Vector3d(0, 0, vehicle_.gravity));
  f.z() = std::max(f.z(), 0.1 * m * vehicle_.gravity);
  const double max_tan = std::tan(p_.max_tilt_deg * M_PI / 180.0);
  const double horizontal = f.head<2>().norm();
  if (horizontal > f.z() * max_tan) f.head<2>() *= f.z() * max_tan / horizontal;

  // Desired attitude from the thrust direction and the yaw.
  const Eigen::Vector3d b3 = f.normalized();
  const Eigen::Vector3d b1c(std::cos(ref.yaw), std::sin(ref.yaw), 0.0);
  Eigen::Vector3d b2 = b3.cross(b1c);
  if (b2.norm() < 1e-6) b2 = b3.cross(Eigen::Vector3d::UnitX());
  b2.normalize();
  const Eigen::Vector3d b1 = b2.cross(b3);
  Eigen::Matrix3d r_des;
  r_des << b1, b2, b3;

  // Geometric attitude control (Lee et al. 2010, eqs. 10-12), gains scaled by the inertia.
  const Eigen::Matrix3d r = s.orientation.toRotationMatrix();
  const Eigen::Vector3d e_r = 0.5 * vee(r_des.transpose() * r - r.transpose() * r_des);
  // Body-rate reference from the reference's jerk (differential flatness, Mellinger & Kumar 2011):
  // h = m / |f| (j - (b3 . j) b3), omega_des = (-h . b2, h . b1, yaw_rate b3_z) in the desired frame.
  const Eigen::Vector3d h = m / f.norm() * (ref.jerk - b3.dot(ref.jerk) * b3);
  const Eigen::Vector3d omega_ref(-h.dot(b2), h.dot(b1), ref.yaw_rate * b3.z());
  const Eigen::Vector3d omega_des = r.transpose() * r_des * omega_ref;
  const Eigen::Vector3d e_w = s.angular_velocity - omega_des;
  const Eigen::Vector3d torque = inertia_ * (-p_.k_attitude * e_r - p_.k_rate * e_w) +
                                 s.angular_velocity.cross(inertia_ * s.angular_velocity);
  const double thrust = f.dot(r.col(2));

  const MixResult mixed = mix(vehicle_, thrust, torque);
  out.rotor_speed = mixed.rotor_speed;
  out.thrust = mixed.thrust;
  out.torque = mixed.torque;
  out.saturated = mixed.saturated;
  return out;
}

}  // namespace swarm::control
