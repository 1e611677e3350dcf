// The cascaded controller flying the ODE quadrotor in-process (no DDS): hover, a 1.5 m/s circle, a
// figure-eight, a 0.5 m step, a quintic B-spline reference; and the mixer's saturation priorities.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "common/control/controller.hpp"
#include "common/math/bspline.hpp"
#include "simulator/physics/physics_world.hpp"
#include "tests/agent/flight_fixtures.hpp"

namespace swarm::control {
namespace {

struct TrackingResult {
  double rms = 0.0;        // position error over the evaluation window [m]
  double max_error = 0.0;
  double max_tilt_deg = 0.0;
  bool finite = true;
  Eigen::Vector3d final_position = Eigen::Vector3d::Zero();
};

using test::oneVehicle;

// Flies `ref` for `duration` s with the controller at 100 Hz and physics at 400 Hz, starting on the reference
// at rest-consistent velocity; errors are taken from `settle` s on.
// `payload` [kg] is added to the simulated vehicle only: the controller does not know about it.
TrackingResult track(const std::function<Reference(double)>& ref, double duration, double settle,
                     double payload = 0.0) {
  const Scenario sc = oneVehicle();
  Scenario heavier = sc;
  heavier.vehicle.mass += payload;
  sim::PhysicsWorld world(heavier);
  const Reference r0 = ref(0.0);
  world.teleport(0, r0.position, Eigen::Quaterniond::Identity(), r0.velocity, sc.vehicle.hoverRotorSpeed());
  world.setMode(0, VehicleMode::kFlying);
  CascadedController controller(ControllerParams(), sc.vehicle);
  TrackingResult out;
  double sum2 = 0.0;
  int n = 0;
  const double dt = 0.01;
  for (int tick = 0; tick * dt < duration; ++tick) {
    const double t = tick * dt;
    const sim::VehicleState s = world.state(0);
    const Reference r = ref(t);
    const ControlOutput u = controller.update({s.position, s.velocity, s.orientation, s.angular_velocity}, r, dt);
    world.setRotorCommand(0, u.rotor_speed);
    for (int k = 0; k < 4; ++k) world.step(dt / 4);
    const double tilt = std::acos(std::clamp((s.orientation * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
    out.max_tilt_deg = std::max(out.max_tilt_deg, tilt * 180.0 / M_PI);
    if (!s.position.allFinite()) out.finite = false;
    if (t >= settle) {
      const double e = (s.position - r.position).norm();
      sum2 += e * e;
      ++n;
      out.max_error = std::max(out.max_error, e);
    }
    out.final_position = s.position;
  }
  out.rms = n ? std::sqrt(sum2 / n) : 0.0;
  std::printf("[ tracking ] %s: rms %.4f m, max %.4f m, max tilt %.1f deg\n",
              ::testing::UnitTest::GetInstance()->current_test_info()->name(), out.rms, out.max_error,
              out.max_tilt_deg);
  return out;
}

TEST(Controller, HoldsHoverWithinTwoCentimetresWithAnUnmodelledPayload) {
  Reference hover;
  hover.position = Eigen::Vector3d(1, -1, 2);
  // 150 g the controller does not know of: it sags, then the integral brings it back.
  const TrackingResult r = track([&](double) { return hover; }, 12.0, 6.0, 0.15);
  EXPECT_LT(r.max_error, 0.02);
  EXPECT_TRUE(r.finite);
  const TrackingResult early = track([&](double) { return hover; }, 4.0, 0.0, 0.15);
  EXPECT_GT(early.max_error, 0.02);  // the disturbance is real: without time to integrate it shows
}

TEST(Controller, TracksACircleAtOnePointFiveMetresPerSecond) {
  const double w = test::kCircleRate;
  auto circle = test::circle;

  const TrackingResult r = track(circle, 2.0 + 2 * 2 * M_PI / w, 2.0);
  EXPECT_LE(r.rms, 0.10) << "max " << r.max_error;
  EXPECT_TRUE(r.finite);
  EXPECT_LT(r.max_tilt_deg, 20.0);
  // And with 150 g the controller does not know of.
  const TrackingResult heavy = track(circle, 2.0 + 2 * 2 * M_PI / w, 2.0, 0.15);
  EXPECT_LE(heavy.rms, 0.10) << "max " << heavy.max_error;
}

TEST(Controller, TracksAFigureEight) {
  const double a = 2.5, w = 0.42;  // peak speed about 1.5 m/s
  auto eight = [&](double t) {
    Reference r;
    r.position = Eigen::Vector3d(a * std::sin(w * t), 0.5 * a * std::sin(2 * w * t), 2.0);
    r.velocity = Eigen::Vector3d(a * w * std::cos(w * t), a * w * std::cos(2 * w * t), 0.0);
    r.acceleration = Eigen::Vector3d(-a * w * w * std::sin(w * t), -2 * a * w * w * std::sin(2 * w * t), 0.0);
    r.jerk = Eigen::Vector3d(-a * w * w * w * std::cos(w * t), -4 * a * w * w * w * std::cos(2 * w * t), 0.0);
    return r;
  };
  const TrackingResult r = track(eight, 2.0 + 2 * 2 * M_PI / w, 2.0);
  EXPECT_LE(r.rms, 0.10) << "max " << r.max_error;
  EXPECT_TRUE(r.finite);
}

TEST(Controller, RecoversFromAHalfMetreStepWithoutBlowingUp) {
  auto step = [&](double t) {
    Reference r;
    r.position = Eigen::Vector3d(t < 1.0 ? 0.0 : 0.5, 0, 2);
    return r;
  };
  const TrackingResult r = track(step, 8.0, 5.0);
  EXPECT_LT(r.max_error, 0.02);  // settled 4 s after the step
  EXPECT_LT(r.max_tilt_deg, ControllerParams().max_tilt_deg + 5.0);
  EXPECT_TRUE(r.finite);
  const TrackingResult during = track(step, 2.5, 1.0);
  EXPECT_LT(during.max_error, 0.5 + 0.15);  // overshoot under 15 cm
}

TEST(Controller, TracksAQuinticBSplineReference) {
  // Starts and ends at rest (repeated end points), wiggling in all three axes in between.
  std::vector<Eigen::Vector3d> cps(5, Eigen::Vector3d(0, 0, 2.3));
  for (int i = 1; i < 16; ++i) cps.emplace_back(0.6 * i, 1.5 * std::sin(0.5 * i), 2.0 + 0.3 * std::cos(0.4 * i));
  for (int i = 0; i < 4; ++i) cps.push_back(cps.back());
  const UniformBSpline s(cps, 6, 0.0, 0.5);
  auto ref = [&](double t) {
    Reference r;
    r.position = s.evaluate(t, 0);
    r.velocity = s.evaluate(t, 1);
    r.acceleration = s.evaluate(t, 2);
    r.jerk = s.evaluate(t, 3);
    return r;
  };
  const TrackingResult r = track(ref, s.endTime() + 2.0, 1.0);
  EXPECT_LE(r.rms, 0.05) << "max " << r.max_error;
}

TEST(Mixer, AttitudeWinsOverThrustAndRollPitchOverYaw) {
  const config::VehicleParams v;
  // Far more thrust than the rotors give, and a roll torque: the torque is kept, the thrust gives way.
  const MixResult a = mix(v, 100.0, Eigen::Vector3d(0.3, 0, 0));
  EXPECT_TRUE(a.saturated);
  EXPECT_NEAR(a.torque.x(), 0.3, 1e-9);
  EXPECT_LT(a.thrust, 100.0);
  for (double w : a.rotor_speed) EXPECT_LE(w, v.rotor_speed_max + 1e-9);
  // A yaw torque that does not fit next to the roll torque is cut; roll stays.
  const MixResult b = mix(v, v.mass * v.gravity, Eigen::Vector3d(1.0, 0, 5.0));
  EXPECT_TRUE(b.saturated);
  EXPECT_NEAR(b.torque.x(), 1.0, 1e-6);
  EXPECT_LT(b.torque.z(), 5.0);
  // Nothing saturated: delivered exactly.
  const MixResult c = mix(v, v.mass * v.gravity, Eigen::Vector3d(0.01, -0.02, 0.001));
  EXPECT_FALSE(c.saturated);
  EXPECT_NEAR(c.thrust, v.mass * v.gravity, 1e-9);
  EXPECT_NEAR((c.torque - Eigen::Vector3d(0.01, -0.02, 0.001)).norm(), 0.0, 1e-12);
  // Zero thrust asked: rotors never go negative.
  const MixResult d = mix(v, -5.0, Eigen::Vector3d(0.05, 0, 0));
  for (double w : d.rotor_speed) EXPECT_GE(w, 0.0);
}

}  // namespace
}  // namespace swarm::control
