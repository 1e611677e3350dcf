#pragma once
// Loop-delay compensation for realtime flight over a network (a Smith predictor with the vehicle's own model).
// The agent closes its attitude loop through DDS: the state it reads is one downlink delay old, and its rotor
// command takes effect one uplink delay later. The world stamps each ground-truth sample with the stamp of the
// command that was in effect (GroundTruth.command_stamp), so the whole loop delay is known per sample; this
// predicts the state at the moment the new command will take effect by flying the vehicle model forward through
// the commands already sent and not yet applied. In lockstep, or with no delay beyond the one tick the loop
// always has, it returns the state unchanged. Plain library: no DDS, no clock.

#include <array>
#include <deque>

#include "common/control/controller.hpp"
#include "common/config/vehicle_params.hpp"

namespace swarm::control {

class LatencyPredictor {
 public:
  explicit LatencyPredictor(const config::VehicleParams& vehicle);

  // The command sent for the tick stamped `stamp` (every tick, in order).
  void sent(double stamp, const std::array<double, 4>& rotor_speed);

  // The state `state` (at `state_stamp`, with the actual rotor speeds `rotor_speed`, after a step under the
  // command stamped `command_stamp`) flown forward over the ticks of dt until the next command applies.
  ControlState predict(const ControlState& state, const std::array<double, 4>& rotor_speed, double state_stamp,
                       double command_stamp, double dt) const;

  // The ticks predict() looks ahead for these stamps: 0 for none, and for a delay beyond kMaxSteps ticks.
  static int steps(double state_stamp, double command_stamp, double dt);
  static constexpr int kMaxSteps = 50;

 private:
  struct Sent {
    double stamp;
    std::array<double, 4> rotor_speed;
  };
  const std::array<double, 4>* commandFor(double stamp, double dt) const;

  config::VehicleParams v_;
  std::deque<Sent> sent_;
};

}  // namespace swarm::control
