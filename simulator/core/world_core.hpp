#pragma once
// The world's mission logic, with no DDS and no wall clock: what swarm-world decides, in one class that a test
// can drive tick by tick. It owns the simulated world (WorldSim: physics, vehicle modes, collisions, lidar) and
// the mission report (MissionRecorder), and keeps one slot per agent:
//   intake   the commands and status samples received for the agent, checked (command_check.hpp) and numbered
//            (sequence numbers, the versions each command announces, which process speaks for the id);
//   joining  an agent joins when it answers the first tick (0, or a resumed mission's); a joined agent whose
//            participant is gone must answer again;
//   loss     an agent that does not answer a lockstep tick in time, or commands a non-finite number, is lost:
//            its vehicle flies the failsafe and leaves the mission;
//   restart  a new process taking over an id starts its numbering again; its vehicle is handed back once the
//            failsafe has landed it;
//   the end  every vehicle still in the mission at its goal (by ground truth, and by its agent's status), or no
//            vehicle left, or the timeout.
// What the middleware knows and the core cannot (that a writer's participant is gone, that the wait for a
// lockstep tick's answers is over) comes in as facts: CommandIn::writer_gone, participantGone(),
// answersOverdue(). The DDS node (simulator/node/world_node.cpp) feeds it from its readers and schedules it
// (lockstep or realtime); tests/support/in_process_mission feeds it from agent cores in the same process.

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/scenario/scenario.hpp"
#include "common/types/lidar_scan.hpp"
#include "idl/agent.h"
#include "idl/world.h"
#include "simulator/report/ground_truth_log.hpp"
#include "simulator/report/mission_recorder.hpp"
#include "simulator/sim/world_sim.hpp"

namespace swarm::sim {

// A writer's participant (its 12-byte GUID prefix): which process sent a sample.
using ProcessId = std::array<std::uint8_t, 12>;

// A swarm/control sample as received.
struct CommandIn {
  ControlCommand sample;
  // How many processes have held the sample's agent id in turn when it came (dds::WriterPin): a count higher
  // than the one before means a new process took the id over.
  std::uint64_t owners = 1;
  ProcessId writer{};
  // The id's writer is no longer matched (its participant left or its lease ended): a non-finite command
  // from it is not taken for the agent's own fault.
  bool writer_gone = false;
};

// A swarm/status sample as received.
struct StatusIn {
  Status sample;
  ProcessId writer{};
};

// A mission a killed world left behind (swarm-world --resume): its ground-truth log and its events.
struct ResumePoint {
  GroundTruthLog log;                  // at least one complete tick
  std::vector<nlohmann::json> events;  // events.jsonl, each an object with "kind" and "agent"
};

// What the world tells of each agent with a tick (swarm/clock's AgentTick): whether it is still flying, and
// the versions of what it shares that its peers wait for in lockstep.
struct AgentListing {
  std::uint32_t id = 0;
  bool live = false;
  std::uint64_t scan_seq = 0;
  std::uint32_t path_version = 0, trajectory_version = 0, priority_version = 0, status_version = 0;
  std::uint64_t pose_seq = 0;
};

// Receives what the core records, as it happens (the files of a mission: ground_truth.csv, events.jsonl).
class WorldObserver {
 public:
  virtual ~WorldObserver() = default;
  // Every vehicle's state once the world advanced to time t.
  virtual void tickRecorded(double /*t*/, const std::vector<VehicleState>& /*states*/) {}
  // An event of the report (a collision, a restart, a hand-back, a resume).
  virtual void event(const nlohmann::json& /*event*/) {}
};

struct WorldCoreOptions {
  bool lockstep = true;
  double timeout_s = 0.0;  // > 0 overrides the scenario's mission timeout [s of sim time]
};

class WorldCore {
 public:
  // `observer` (optional) must outlive the core. With `resume`, the mission goes on from the last tick of its
  // log: the report covers the whole mission (the log's ticks and the events are replayed into it).
  WorldCore(const Scenario& scenario, const WorldCoreOptions& options, WorldObserver* observer = nullptr,
            const ResumePoint* resume = nullptr);

  // --- intake, in arrival order ---
  void command(const CommandIn& in);
  void status(const StatusIn& in);
  // A sample the middleware refused before it got here (it does not decode, a second process for the id, an
  // unknown id, another agent's partition): counted in the report and logged.
  void refuse(std::uint32_t agent_id, const std::string& reason);
  // The waiting phase: agent `id` answered, but its participant is gone (this world dropped it), so it must
  // answer again over a connection that works. Returns whether it had joined.
  bool participantGone(std::uint32_t id);
  // Lockstep: the wait for the current tick's answers is over. The agents still flying that did not answer
  // (or whose announced status did not come) are lost; returns their ids.
  std::vector<std::uint32_t> answersOverdue();

  // --- the waiting phase ---
  bool allJoined() const;
  std::vector<std::uint32_t> notJoined() const;
  // What the current lockstep tick still waits for, over the agents still flying.
  struct Missing {
    std::uint64_t commands = 0;  // answers not received
    std::uint64_t statuses = 0;  // answered, but the status version it announced has not come
    bool none() const { return commands == 0 && statuses == 0; }
  };
  Missing missing() const;

  // --- a tick ---
  struct End {
    std::string reason;
    bool timed_out = false;
  };
  struct StepResult {
    std::vector<ContactEpisode> collisions;  // this tick's
    std::optional<End> end;                  // the mission is over
  };
  // Hands back the vehicles of restarted agents that the failsafe has landed, applies each command received
  // for this tick once, advances the world, records the tick, and applies the end rules. When the mission goes
  // on, the next tick's scans are cast if due.
  StepResult step();

  // --- what a tick shares ---
  std::uint64_t tick() const { return sim_.tick(); }
  double time() const { return sim_.time(); }
  double dt() const { return sim_.dt(); }
  std::size_t vehicleCount() const { return sim_.vehicleCount(); }
  int indexOf(std::uint32_t id) const { return sim_.indexOf(id); }  // -1 for an id not in the scenario
  VehicleState state(std::size_t index) const { return sim_.state(index); }
  // The stamp of the command in effect for vehicle `index` (GroundTruth.command_stamp), -1 before any.
  double appliedStamp(std::size_t index) const { return slots_[index].applied_stamp; }
  std::vector<AgentListing> listing() const;
  // The scans cast since the last call (by vehicle index), and every vehicle's last scan (seq 0: none yet).
  std::vector<std::size_t> takeFreshScans();
  const LidarScanData& lastScan(std::size_t index) const { return scans_[index]; }
  bool scanTick() const { return sim_.scanDue(); }

  // --- the report ---
  bool lost(std::size_t index) const { return slots_[index].lost; }
  const std::vector<std::uint32_t>& restartedAgents() const { return restarted_; }
  // The mission report, with the lost and restarted agents and the events filled in.
  nlohmann::json report(MissionRecorder::Context context) const;
  bool success() const { return recorder_.success(); }
  MissionRecorder& recorder() { return recorder_; }
  const MissionRecorder& recorder() const { return recorder_; }
  double timeout() const { return timeout_s_; }
  std::uint64_t startTick() const { return start_tick_; }
  const Scenario& scenario() const { return sc_; }

 private:
  struct PendingStatus {
    ProcessId writer;
    Status status;
  };
  struct Slot {
    bool joined = false;
    bool lost = false;
    bool has_command = false;     // a valid command for the tick being waited on
    double command_stamp = -1.0;  // of the command waiting to be applied
    double applied_stamp = -1.0;  // of the command in effect
    VehicleCommand command;
    std::uint64_t last_seq = 0;
    AgentListing listed;                        // the versions its last accepted command announced
    std::uint32_t status_seen = 0;              // the newest swarm/status version applied
    std::vector<PendingStatus> pending_status;  // received, not yet covered by an accepted command
    bool done = false;                          // its status says goal reached
    std::vector<std::uint32_t> peers_down, peers_off;  // what its last applied status names
    std::optional<AgentState> state;                   // and the state it gives (an agent_state event when it changes)
    std::uint64_t owner = 0;                    // CommandIn::owners of the id's last command
    std::optional<ProcessId> speaker;           // the process that speaks for the id
    bool rejoining = false;  // a new process took the id over; its vehicle is handed back once landed
  };

  bool waitingOn(std::size_t i) const { return !slots_[i].lost && sim_.inMission(i); }
  void takenOver(std::size_t i);
  void handBackRestarted();
  void applyStatuses();
  void peersSeen(Slot& slot, const Status& st);
  std::optional<End> ended() const;
  void castScansIfDue();
  void event(nlohmann::json j);
  void collision(const ContactEpisode& e);
  void declareLost(std::size_t i);

  const Scenario& sc_;
  WorldCoreOptions options_;
  WorldObserver* observer_;
  double timeout_s_;
  WorldSim sim_;
  MissionRecorder recorder_;
  std::vector<Slot> slots_;
  std::vector<LidarScanData> scans_;
  std::vector<std::size_t> fresh_scans_;
  std::vector<nlohmann::json> events_;
  std::vector<std::uint32_t> restarted_;  // agents whose id a new process took over
  std::uint64_t start_tick_ = 0;          // the tick agents join at: 0, or where a resumed mission goes on
};

// Reads what a killed world left in its folder: ground_truth.csv (readGroundTruthLog's checks) and
// events.jsonl (a missing file is no events). Throws std::invalid_argument naming the file and line.
ResumePoint readResumePoint(const std::string& ground_truth_path, const std::string& events_path,
                            const Scenario& scenario);

}  // namespace swarm::sim
