#pragma once
// An agent's DDS boundary (the only DDS-aware layer of agent/): it feeds what its readers receive to the
// agent's side of the lockstep barrier (tick_barrier.hpp: validation, and a tick handed over once everything
// the world listed for it has arrived, with exactly the listed versions of what peers shared), hands the
// tick to the agent's core (agent/core) as a TickInput, and writes the samples of the TickOutput it produces
// (own_samples.hpp). What is left here is DDS: readers, writers, waiting, and a participant made anew.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "agent/core/agent_core.hpp"
#include "agent/node/link_watch.hpp"
#include "agent/node/own_samples.hpp"
#include "agent/node/tick_barrier.hpp"
#include "common/core/wakeup.hpp"
#include "common/dds/options.hpp"

namespace swarm::dds {
class Participant;
template <class T>
class Reader;
template <class T>
class Writer;
}  // namespace swarm::dds

namespace swarm {
class Clock;
class GroundTruth;
class LidarScan;
class ControlCommand;
class Pose;
class Status;
class Path;
class Priority;
class Trajectory;
struct Scenario;
}  // namespace swarm

namespace swarm::agent {

enum class TickStatus { kTick, kEnded, kTimeout };

class AgentLink {
 public:
  // Samples from ids that are not the scenario's are rejected, and sizes are checked against its sensors.
  AgentLink(const dds::DdsOptions& options, std::uint32_t agent_id, const Scenario& scenario);
  ~AgentLink();
  AgentLink(const AgentLink&) = delete;
  AgentLink& operator=(const AgentLink&) = delete;

  // Waits for the next tick to act on (lockstep: the next one in order; realtime: the newest) and for the
  // samples its barrier lists. kEnded once the world says the mission is over.
  TickStatus waitTick(std::chrono::milliseconds timeout, TickInput& out);

  // Publishes what the core produced for `tick`: pose, path, priority messages, trajectory and status first,
  // then the command, which announces their versions (the lockstep barrier).
  void answer(const TickInput& tick, const TickOutput& output);

  // The command answering `tick`; rotor speeds are clamped to [0, rotor_speed_max] before they leave, and a
  // non-finite one is sent as it is (a fault: the world flies the failsafe).
  // With a setpoint, the command is COMMAND_SETPOINT (zero rotor speeds); a non-finite one goes out as it is.
  void sendCommand(const TickInput& tick, const std::array<double, 4>& rotor_speed, bool armed,
                   const std::optional<control::Reference>& setpoint = std::nullopt);
  // The own pose estimate for peers.
  void publishPose(double stamp, const OwnState& estimate, double position_sigma);
  void publishStatus(double stamp, const StatusReport& status);
  // The own plans for peers, announced in the next command so peers wait for them in lockstep. Paths and
  // trajectories carry the planner's version (it must increase); priority samples are numbered here.
  // Return the version sent, or 0 when the middleware refused the sample (then it is not announced).
  std::uint32_t publishPath(double stamp, const planning::SharedPath& path);
  std::uint32_t publishPriority(double stamp, const planning::PriorityMessage& message);
  std::uint32_t publishTrajectory(double stamp, const planning::SharedTrajectory& trajectory);

  std::uint64_t rejectedSamples() const { return rejected_; }
  std::uint64_t overflowedSamples() const { return overflowed_; }
  std::uint64_t refusedWrites() const { return refused_; }
  // How many times the participant was made anew (watchLink).
  std::uint64_t reconnects() const { return reconnects_; }
  // The agent's participant (tests add writers of their own to it).
  dds::Participant& participant() { return *participant_; }
  std::uint32_t id() const { return id_; }

 private:
  // Samples the readers dropped (another process's under a pinned id, dds::WriterPin; bytes that do not decode)
  // count as rejected; logged once per topic and key.
  void countDropped();
  // Makes the participant and every reader and writer; reconnect() makes them anew and writes the last samples
  // of each own topic again.
  void connect();
  void reconnect();
  // Makes the participant anew when the rule says it is dead to the world or to a peer (link_watch.hpp).
  void watchLink();
  template <class R>
  void countDropped(const R& reader, const char* topic);
  void reject(const std::string& what);
  void feedBarrier();
  // What this agent does not hear yet of the peers the last tick lists live: the first peer whose process is not
  // matched with all four peer readers and the readers of all four shared-topic writers ("" when none).
  std::string unmatchedPeer() const;
  // Writes a sample; false (counted and logged) when the middleware refused it.
  template <class S>
  bool write(dds::Writer<S>& writer, const char* topic, const S& sample);
  // A shared sample on its topic's writer.
  bool send(const Pose& sample);
  bool send(const Path& sample);
  bool send(const Priority& sample);
  bool send(const Trajectory& sample);
  bool send(const Status& sample);
  // send(), and a refused sample withdrawn (not announced in the next command).
  template <class S>
  bool publish(const S& sample);
  void sendCommand(const TickInput& tick, const ControlCommand& command, bool fault);

  std::uint32_t id_;
  dds::DdsOptions options_;      // this agent's, for connect()
  std::set<std::uint32_t> ids_;  // the scenario's agents
  TickBarrier barrier_;
  OwnSamples samples_;
  Wakeup wakeup_;
  LinkWatch watch_;
  std::chrono::steady_clock::time_point watched_at_{};  // the last watchLink() that asked the rule
  std::uint64_t reconnects_ = 0;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<Clock>> clock_;
  // In realtime, besides clock_: best effort, so that a tick lost on the link does not hold back the newer ones
  // until it is repaired. Made once the world's clock says realtime.
  std::unique_ptr<dds::Reader<Clock>> clock_realtime_;
  std::unique_ptr<dds::Reader<GroundTruth>> ground_truth_;
  std::unique_ptr<dds::Reader<LidarScan>> lidar_;
  std::unique_ptr<dds::Reader<Pose>> peer_poses_;
  std::unique_ptr<dds::Reader<Path>> peer_paths_;
  std::unique_ptr<dds::Reader<Priority>> peer_priorities_;
  std::unique_ptr<dds::Reader<Trajectory>> peer_trajectories_;
  std::unique_ptr<dds::Writer<ControlCommand>> control_;
  std::unique_ptr<dds::Writer<Pose>> pose_;
  std::unique_ptr<dds::Writer<Status>> status_;
  std::unique_ptr<dds::Writer<Path>> path_;
  std::unique_ptr<dds::Writer<Priority>> priority_;
  std::unique_ptr<dds::Writer<Trajectory>> trajectory_;
  std::uint64_t fed_ground_truth_ = 0, fed_scan_ = 0;  // the newest own samples fed to the barrier
  bool first_tick_seen_ = false;
  std::string join_wait_;  // while a waiting-phase tick is held back: what for (unmatchedPeer())
  std::uint64_t rejected_ = 0;
  std::uint64_t overflowed_ = 0;                       // in the readers' queues (their sum at the last countDropped())
  std::uint64_t overflow_base_ = 0;                    // what the readers of earlier participants had overflowed
  std::uint64_t refused_ = 0;                          // writes the middleware refused
  bool faulted_ = false;                               // a non-finite command went out
  std::map<std::string, std::uint64_t> dropped_seen_;  // by "topic key" and "topic malformed"
};

}  // namespace swarm::agent
