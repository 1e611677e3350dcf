#pragma once
// What an agent shares, as the IDL samples it writes, with no DDS: its TickOutput converted and numbered
// (sequence numbers, the versions of paths, trajectories, priority messages and statuses, announced in the
// command that answers the tick). AgentLink writes these samples; `swarm-agent --replay` makes them from a
// replayed tick and compares them, byte for byte, with the recorded ones.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "agent/core/agent_core.hpp"
#include "agent/node/peer_samples.hpp"
#include "idl/agent.h"
#include "idl/world.h"

namespace swarm::agent {

class OwnSamples {
 public:
  OwnSamples(std::uint32_t id, double rotor_speed_max) : id_(id), rotor_speed_max_(rotor_speed_max) {}

  // A restarted agent's samples are numbered after its previous process's (TickBarrier::previousProcess).
  void continueAfter(const ListedVersions& previous);

  // Each maker numbers its sample as sent. When the middleware refuses it, withdraw() puts the topic's
  // announced version back, so the next command does not announce what nobody can receive.
  Pose pose(double stamp, const OwnState& estimate, double position_sigma);
  Path path(double stamp, const planning::SharedPath& path);  // throws std::logic_error if versions do not increase
  Priority priority(double stamp, const planning::PriorityMessage& message);
  Trajectory trajectory(double stamp, const planning::SharedTrajectory& trajectory);
  struct Counters {
    std::uint64_t rejected = 0, overflowed = 0, refused = 0, reconnects = 0;
  };
  Status status(double stamp, const StatusReport& report, const Counters& counters);
  void withdraw(const Pose&) { pose_seq_ = previous_pose_seq_; }
  void withdraw(const Path&) { path_version_ = previous_path_version_; }
  void withdraw(const Priority&) { priority_version_ = previous_priority_version_; }
  void withdraw(const Trajectory&) { trajectory_version_ = previous_trajectory_version_; }
  void withdraw(const Status&) {
    --status_version_;
    --status_seq_;
  }

  // Everything that answers `tick`, in the order it goes out: the pose, path, priority messages, trajectory and
  // status of `output`, each handed to `send` as it is made, then the command that announces their versions
  // (returned, for the caller to send). `send(sample)` returns false when the sample could not go out; it is
  // then withdrawn, so the command does not announce it. `counters()` is asked only for a status.
  template <class Send, class CountersFn>
  ControlCommand answer(const TickInput& tick, const TickOutput& output, Send&& send, CountersFn&& counters,
                        bool& fault) {
    const auto out = [&](auto sample) {
      if (!send(sample)) withdraw(sample);
    };
    // A pose is stamped with the time of the state it describes: in realtime the own ground truth can be newer
    // than the tick being answered (in lockstep the two are the same).
    if (output.share_pose) out(pose(output.estimate.stamp, output.estimate, output.position_sigma));
    if (output.path) out(path(tick.time, *output.path));
    for (const planning::PriorityMessage& m : output.messages) out(priority(tick.time, m));
    if (output.trajectory) out(trajectory(tick.time, *output.trajectory));
    if (output.status) out(status(tick.time, *output.status, counters()));
    return command(tick, output.rotor_speed, output.armed, output.setpoint, fault);
  }

  // The command answering `tick`, announcing the versions sent. Rotor speeds are clamped to
  // [0, rotor_speed_max]; a non-finite one (or a non-finite setpoint) goes out as it is: it is a fault of this
  // agent and the world flies the failsafe. `fault` is set when the command carries one.
  ControlCommand command(const TickInput& tick, const std::array<double, 4>& rotor_speed, bool armed,
                         const std::optional<control::Reference>& setpoint, bool& fault);

 private:
  std::uint32_t id_;
  double rotor_speed_max_;
  std::uint64_t command_seq_ = 0, pose_seq_ = 0, status_seq_ = 0, path_seq_ = 0, priority_seq_ = 0, trajectory_seq_ = 0;
  std::uint32_t status_version_ = 0, path_version_ = 0, priority_version_ = 0, trajectory_version_ = 0;
  std::uint64_t previous_pose_seq_ = 0;
  std::uint32_t previous_path_version_ = 0, previous_priority_version_ = 0, previous_trajectory_version_ = 0;
  // A restarted agent's first pose and priority sample are numbered above these.
  std::uint64_t pose_floor_ = 0;
  std::uint32_t priority_floor_ = 0;
};

}  // namespace swarm::agent
