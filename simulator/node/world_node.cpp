#include "simulator/node/world_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>

#include "common/dds/convert.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"
#include "simulator/node/command_check.hpp"
#include "simulator/node/world_description.hpp"
#include "simulator/report/ground_truth_log.hpp"
#include "simulator/report/mission_recorder.hpp"
#include "simulator/sim/world_sim.hpp"

namespace swarm::sim {
namespace {

// The loop's Wakeup channels: what a waiting loop sleeps for.
constexpr int kCommandChannel = 1;
constexpr int kStatusChannel = 2;

using WallClock = std::chrono::steady_clock;

using dds::toEigen;
using dds::toIdl;

double seconds(WallClock::duration d) { return std::chrono::duration<double>(d).count(); }

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The world as flown (the forest generated), for plots and tools.
nlohmann::json worldJson(const Scenario& sc, const MissionRecorder& recorder) {
  nlohmann::json obstacles = nlohmann::json::array();
  for (const Obstacle& o : sc.obstacles) {
    nlohmann::json j = {{"center", vec(o.center)}, {"from_forest", o.from_forest}};
    if (o.shape == Obstacle::Shape::kBox) {
      j["type"] = "box";
      j["size"] = vec(o.size);
    } else {
      j["type"] = "cylinder";
      j["radius"] = o.radius;
      j["height"] = o.height;
    }
    obstacles.push_back(j);
  }
  nlohmann::json agents = nlohmann::json::array();
  for (const AgentSpec& a : sc.agents) {
    nlohmann::json shortest = nullptr;
    if (const auto& path = recorder.shortestPath(a.id)) {
      shortest = nlohmann::json::array();
      for (const Eigen::Vector2d& p : path->points) shortest.push_back({p.x(), p.y()});
    }
    agents.push_back({{"id", a.id},
                      {"priority", a.priority},
                      {"start", vec(a.start)},
                      {"goal", vec(a.goal)},
                      {"shortest_path", shortest}});
  }
  return {{"scenario", sc.name},
          {"seed", sc.seed},
          {"bounds", {{"min", vec(sc.bounds.min)}, {"max", vec(sc.bounds.max)}}},
          {"vehicle_radius_m", sc.vehicle.radius},
          {"goal_tolerance_m", sc.mission.goal_tolerance_m},
          {"obstacles", obstacles},
          {"agents", agents}};
}

// One agent as the world sees it.
struct Slot {
  bool joined = false;
  bool lost = false;
  bool has_command = false;  // a valid command for the tick being waited on
  std::uint64_t command_tick = 0;
  double command_stamp = -1.0;  // of the command waiting to be applied
  double applied_stamp = -1.0;  // of the command in effect (GroundTruth.command_stamp)
  VehicleCommand command;
  std::uint64_t last_seq = 0;
  std::uint32_t path_version = 0, trajectory_version = 0, priority_version = 0, status_version = 0;
  std::uint64_t pose_seq = 0;
  std::uint64_t scan_seq = 0;
  std::uint32_t status_seen = 0;  // newest swarm/status version applied
  struct PendingStatus {
    eprosima::fastrtps::rtps::GuidPrefix_t writer;  // its writer's participant
    Status status;
  };
  std::vector<PendingStatus> pending_status;  // received, not yet covered by an accepted command
  bool done = false;                          // its status says goal reached
  std::uint64_t owner = 0;  // Received::owners of the id's last command: which process speaks for it
  std::optional<eprosima::fastrtps::rtps::GuidPrefix_t> speaker;  // that process's participant
  bool rejoining = false;              // a new process took over the id; its vehicle is handed back once landed
  WallClock::time_point last_heard;
};

class WorldNode {
 public:
  WorldNode(const Scenario& sc, const dds::DdsOptions& dds_options, const WorldOptions& options)
      : sc_(sc),
        options_(options),
        sim_(sc),
        recorder_(sc),
        participant_(dds_options.forAgents(sc.agentIds()).as(dds::kWorldIdentity), "swarm-world"),
        clock_w_(participant_),
        collision_w_(participant_),
        world_w_(participant_),
        fleet_w_(participant_),
        // Each agent id is its first process's (dds::WriterPin): a second one's samples are dropped and counted.
        // In realtime best effort: a lost command must not hold back the ones after it.
        // Only a well-formed command under a scenario id claims that id (garbage sent before the agent started
        // must not lock the agent out). (sim_ and sc_ are made before command_r_.)
        command_r_(participant_,
                   {65536, std::nullopt, "", &wakeup_, "", options.lockstep ? "" : "swarm/control/realtime",
                    dds::WriterPin::kPerKey, kCommandChannel},
                   [this](const ControlCommand& c) {
                     return sim_.indexOf(c.agent_id()) >= 0 && commandProblem(c, sc_.vehicle.rotor_speed_max).empty();
                   }),
        status_r_(participant_, {4096, std::nullopt, "", &wakeup_, "", "", dds::WriterPin::kAny, kStatusChannel}),
        slots_(sc.agents.size()),
        scans_(sc.agents.size()) {
    timeout_s_ = options.timeout_s > 0 ? options.timeout_s : sc.mission.timeout_s;
    // Each vehicle's ground truth and scans go to its own partition: over the wire, agent K receives only its
    // own (a scan is ~50-100 kB, 10 Hz; every agent receiving every scan cost N times the lidar bandwidth).
    for (const AgentSpec& a : sc.agents) own_.push_back(std::make_unique<OwnWriters>(participant_, a.id));
    sent(world_w_.write(describeWorld(sc)), "swarm/world");
    std::filesystem::create_directories(options.out_dir);
    writeJson(options.out_dir + "/world.json", worldJson(sc, recorder_));
    const std::string gt_path = options.out_dir + "/ground_truth.csv";
    const std::string events_path = options.out_dir + "/events.jsonl";
    if (options.resume) resume(gt_path, events_path);
    gt_log_ = std::fopen(gt_path.c_str(), options.resume ? "a" : "w");
    if (gt_log_ == nullptr) throw std::runtime_error("cannot write " + gt_path);
    if (!options.resume) writeGroundTruthHeader(gt_log_);
    events_log_ = std::fopen(events_path.c_str(), options.resume ? "a" : "w");
    if (events_log_ == nullptr) throw std::runtime_error("cannot write " + events_path);
    if (options.resume) event({{"t", sim_.time()}, {"kind", "world_resumed"}});
  }
  ~WorldNode() {
    if (gt_log_ != nullptr) std::fclose(gt_log_);
    if (events_log_ != nullptr) std::fclose(events_log_);
  }

  WorldExit run(const std::atomic<bool>& stop) {
    const auto wall_start = WallClock::now();
    if (!waitForAgents(stop)) return WorldExit::kCouldNotStart;
    if (options_.resume) {
      spdlog::info("the agents answered; mission '{}' goes on at t={:.2f} s ({} clock)", sc_.name, sim_.time(),
                   options_.lockstep ? "lockstep" : "realtime");
    } else {
      spdlog::info("all {} agents joined; mission '{}' starts ({} clock)", sc_.agents.size(), sc_.name,
                   options_.lockstep ? "lockstep" : "realtime");
    }
    const auto run_start = WallClock::now();
    auto schedule = run_start;              // realtime: the wall time of start_time, moved on when the world slips
    const double start_time = sim_.time();  // 0, or where a resumed mission goes on
    std::string end_reason;
    bool timed_out = false;
    double next_progress = 5.0;
    auto tick_start = WallClock::now();
    while (true) {
      handBackRestarted();
      // Each command is applied once; the world holds the vehicle's last rotor command until the next one.
      for (std::size_t i = 0; i < slots_.size(); ++i) {
        if (slots_[i].has_command) {
          sim_.command(i, slots_[i].command);
          slots_[i].applied_stamp = slots_[i].command_stamp;
        }
        slots_[i].has_command = false;
      }
      for (const ContactEpisode& e : sim_.advance()) onCollision(e);
      recordTick();
      readStatus();
      if (stop) {
        end_reason = "stopped by a signal";
        break;
      }
      if (missionComplete(end_reason)) break;
      if (sim_.time() >= timeout_s_ - 1e-9) {
        end_reason = "timeout";
        timed_out = true;
        break;
      }
      if (sim_.time() >= next_progress) {
        next_progress += 5.0;
        logProgress(run_start, start_time);
      }
      const bool scan_tick = sim_.scanDue();
      publishTick(PHASE_RUNNING);
      if (options_.lockstep) {
        const auto sent = WallClock::now();
        waitForCommands(stop);
        const auto answered = WallClock::now();
        // Where a lockstep tick's wall time goes: the world's own share (applying commands, stepping, recording,
        // casting the due scans, publishing) and the wait for the agents' answers, on scan ticks and others.
        recorder_.lockstepTick(1e3 * seconds(sent - tick_start), scan_tick, 1e3 * seconds(answered - sent));
        tick_start = answered;
      } else {
        const double wall_target = (sim_.time() - start_time) / options_.realtime_factor;
        auto due =
            schedule + std::chrono::duration_cast<WallClock::duration>(std::chrono::duration<double>(wall_target));
        // A world that fell behind (a loaded host) catches up by kMaxCatchUpS at most, and lets sim time slip
        // beyond that: racing through a backlog of ticks would run the clock faster than R x wall time, the
        // agents could not answer in time, and every vehicle would fail safe for the world's own stall.
        if (const auto behind = WallClock::now() - due; behind > kMaxCatchUp) {
          schedule += behind - kMaxCatchUp;
          due += behind - kMaxCatchUp;
          if (slipped_s_ == 0.0) {
            spdlog::warn(
                "t={:.2f} s: the world fell {:.0f} ms behind real time; sim time slips instead of racing to "
                "catch up",
                sim_.time(), seconds(behind) * 1e3);
          }
          slipped_s_ += seconds(behind - kMaxCatchUp);
        }
        std::this_thread::sleep_until(due);
        collectCommands();
      }
    }
    if (slipped_s_ > 0.0) spdlog::info("the world let sim time slip by {:.2f} s of wall time in all", slipped_s_);
    publishTick(PHASE_ENDED);
    clock_w_.waitForAcknowledgments(1.0);
    MissionRecorder::Context ctx;
    ctx.clock = options_.lockstep ? "lockstep" : "realtime";
    ctx.secure = participant_.options().secure();
    ctx.sim_time_s = sim_.time();
    ctx.wall_time_s = seconds(WallClock::now() - wall_start);
    ctx.run_wall_time_s = seconds(WallClock::now() - run_start);
    ctx.timed_out = timed_out;
    ctx.end_reason = end_reason;
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      if (slots_[i].lost) ctx.lost_agents.push_back(sc_.agents[i].id);
    }
    ctx.restarted_agents = restarted_;
    recorder_.worldDrops({0, command_r_.overflowed() + status_r_.overflowed(), refused_writes_});
    nlohmann::json report = recorder_.report(ctx);
    report["events"] = events_;
    writeJson(options_.out_dir + "/report.json", report);
    std::fflush(gt_log_);
    const bool ok = recorder_.success() && end_reason != "stopped by a signal";
    spdlog::info("mission ended ({}): {}; sim {:.2f} s, wall {:.2f} s; report in {}/report.json", end_reason,
                 ok ? "success" : "failed", ctx.sim_time_s, ctx.wall_time_s, options_.out_dir);
    return ok ? WorldExit::kSuccess : WorldExit::kMissionFailed;
  }

 private:
  // --resume: the mission a killed world left in out_dir goes on from the last complete tick of its
  // ground-truth log. The report covers the whole mission: the log's ticks and the events (collisions, restarts)
  // are replayed into the recorder. What the killed process counted of refused commands and drops is gone.
  void resume(const std::string& gt_path, const std::string& events_path) {
    const GroundTruthLog log = readGroundTruthLog(gt_path, sc_);
    if (log.ticks.empty()) {
      throw std::invalid_argument(gt_path + ": no complete tick to resume from (start the mission afresh)");
    }
    for (const LoggedTick& t : log.ticks) recorder_.record(t.t, t.states);
    std::ifstream events(events_path);
    std::string line;
    for (int number = 1; std::getline(events, line); ++number) {
      if (line.empty()) continue;
      nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_discarded() || !j.is_object() || !j.contains("kind") || !j.contains("agent")) {
        throw std::invalid_argument(events_path + ":" + std::to_string(number) + ": not an event");
      }
      const std::string kind = j.value("kind", "");
      if (kind == "obstacle" || kind == "ground" || kind == "inter_agent") {
        ContactEpisode e;
        e.kind = kind == "inter_agent"
                     ? ContactEpisode::Kind::kVehicle
                     : (kind == "ground" ? ContactEpisode::Kind::kGround : ContactEpisode::Kind::kObstacle);
        e.vehicle = j.value("agent", 0u);
        e.other_vehicle = j.value("other_agent", 0u);
        recorder_.collision(e);
      }
      if (kind == "restarted") restarted_.push_back(j.value("agent", 0u));
      events_.push_back(std::move(j));
    }
    const LoggedTick& last = log.ticks.back();
    std::filesystem::resize_file(gt_path, log.complete_bytes);  // a tick the killed world did not finish
    sim_.resumeAt(last.tick, last.states);
    start_tick_ = last.tick;
    for (std::size_t i = 0; i < slots_.size(); ++i) slots_[i].lost = last.states[i].mode == VehicleMode::kLost;
    spdlog::warn("resuming mission '{}' at t={:.2f} s (tick {}) from {}", sc_.name, last.t, last.tick, gt_path);
  }

  // An event for the report, also appended to events.jsonl at once (a resumed world reads it back).
  void event(nlohmann::json j) {
    if (events_log_ != nullptr) {
      std::fprintf(events_log_, "%s\n", j.dump().c_str());
      std::fflush(events_log_);
    }
    events_.push_back(std::move(j));
  }

  // The waiting phase: republish the first tick (0, or a resumed mission's) until every agent answered it.
  bool waitForAgents(const std::atomic<bool>& stop) {
    const auto deadline = WallClock::now() + std::chrono::duration_cast<WallClock::duration>(
                                                 std::chrono::duration<double>(sc_.world.start_timeout_s));
    castScansIfDue();
    while (true) {
      publishTick(PHASE_WAITING);
      wakeup_.waitFor([&] { return allJoined(); }, std::chrono::milliseconds(200));
      collectCommands();
      // An agent that answered counts only while its command writer is still matched: one whose participant
      // this world dropped (no announcement within its lease) must answer again, over a connection that
      // works, before the mission starts without it.
      for (std::size_t i = 0; i < slots_.size(); ++i) {
        if (slots_[i].joined && !command_r_.pinned(sc_.agents[i].id)) {
          spdlog::warn("agent {} answered, but its participant is gone: waiting for it to answer again",
                       sc_.agents[i].id);
          slots_[i].joined = false;
        }
      }
      if (allJoined()) return true;
      if (stop) {
        spdlog::error("stopped while waiting for agents");
        return false;
      }
      if (WallClock::now() > deadline) {
        std::string missing;
        for (std::size_t i = 0; i < slots_.size(); ++i) {
          if (!slots_[i].joined) missing += (missing.empty() ? "" : ", ") + std::to_string(sc_.agents[i].id);
        }
        spdlog::error("agents {} did not join within {} s (world.start_timeout_s)", missing, sc_.world.start_timeout_s);
        // How far discovery got, to tell a process that never came from one that is not matched.
        for (std::size_t i = 0; i < slots_.size(); ++i) {
          if (slots_[i].joined) continue;
          const int readers = own_[i]->ground_truth.matchedReaders();
          spdlog::error(
              "agent {}: its ground truth has {} reader(s) matched, its scans {}; commands from it: {}{}",
              sc_.agents[i].id, readers, own_[i]->lidar.matchedReaders(),
              slots_[i].last_seq == 0 ? std::string("none") : "up to seq " + std::to_string(slots_[i].last_seq),
              readers > 0 && slots_[i].last_seq == 0
                  ? " (it is there: an agent answers once it hears every peer, its log says whom it waits for)"
                  : "");
        }
        spdlog::error("the command reader has {} writer(s) matched, the status reader {}", command_r_.matchedWriters(),
                      status_r_.matchedWriters());
        return false;
      }
    }
  }

  // Every agent whose vehicle is in the mission answered the first tick (tick 0, or a resumed mission's).
  bool allJoined() {
    collectCommands();
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      if (!slots_[i].joined && waitingOn(i)) return false;
    }
    return true;
  }

  // Lockstep: wait until every agent still flying answered the current tick, and the world holds the status
  // version that answer announced (the mission's end depends on it); declare silent agents lost.
  void waitForCommands(const std::atomic<bool>& stop) {
    const auto timeout = std::chrono::duration<double>(sc_.world.lost_agent_timeout_s);
    const auto start = WallClock::now();
    // Sleeps until as many commands (or statuses) have come as are missing: one wake-up per tick, not one per agent.
    auto all = [&](int& channel, std::uint64_t& samples) {
      collectCommands();
      readStatus();
      std::uint64_t commands = 0, statuses = 0;
      for (std::size_t i = 0; i < slots_.size(); ++i) {
        if (!waitingOn(i)) continue;
        commands += !slots_[i].has_command;
        statuses += slots_[i].has_command && slots_[i].status_seen < slots_[i].status_version;
      }
      channel = commands > 0 ? kCommandChannel : kStatusChannel;
      samples = commands > 0 ? commands : statuses;
      return commands == 0 && statuses == 0;
    };
    int channel = 0;
    std::uint64_t samples = 0;
    while (!all(channel, samples)) {
      if (stop) return;
      wakeup_.waitFor(all, std::chrono::milliseconds(100));
      if (WallClock::now() - start > timeout) {
        for (std::size_t i = 0; i < slots_.size(); ++i) {
          if (waitingOn(i) && (!slots_[i].has_command || slots_[i].status_seen < slots_[i].status_version)) {
            spdlog::warn("agent {} silent for {} s at tick {}: declared lost, its vehicle goes to failsafe",
                         sc_.agents[i].id, sc_.world.lost_agent_timeout_s, sim_.tick());
            slots_[i].lost = true;
            sim_.declareLost(i);
          }
        }
        return;
      }
    }
  }

  bool waitingOn(std::size_t i) const { return !slots_[i].lost && sim_.inMission(i); }

  void reject(std::uint32_t id, const std::string& reason) {
    recorder_.rejectedCommand(sim_.indexOf(id) >= 0 ? id : 0, reason);
    const std::uint64_t n = recorder_.rejectedTotal();
    if (n <= 10 || n % 1000 == 0) spdlog::warn("rejected swarm/control sample #{} from agent {}: {}", n, id, reason);
  }

  void collectCommands() {
    for (std::uint64_t n = command_r_.malformed(); command_malformed_ < n; ++command_malformed_) {
      reject(0, "a sample that does not decode");
    }
    for (const auto& [id, n] : command_r_.intruders()) {
      for (std::uint64_t& seen = command_intruders_[id]; seen < n; ++seen) {
        reject(id, "a second process speaking for the agent id");
      }
    }
    for (const auto& [id, n] : command_r_.unknownIds()) {
      for (std::uint64_t& seen = command_unknown_[id]; seen < n; ++seen) reject(id, "unknown agent id");
    }
    for (const auto& [id, n] : command_r_.foreign()) {
      for (std::uint64_t& seen = command_foreign_[id]; seen < n; ++seen) {
        reject(id, "written in another agent's partition");
      }
    }
    for (const auto& received : command_r_.takeReceived()) {
      const ControlCommand& c = received.sample;
      const int index = sim_.indexOf(c.agent_id());
      if (index < 0) {
        reject(c.agent_id(), "unknown agent id");
        continue;
      }
      Slot& s = slots_[static_cast<std::size_t>(index)];
      if (received.owners > s.owner) {
        s.speaker = received.writer;
        if (s.owner > 0) takenOver(static_cast<std::size_t>(index));
        s.owner = received.owners;
      }
      // A non-finite rotor speed or setpoint from the agent that owns the id (it joined and its writer holds
      // the id, so no other process's sample gets here) is the agent's fault, not a sample to skip: its
      // vehicle flies the failsafe at once and leaves the mission.
      if (s.joined && !s.lost && command_r_.pinned(c.agent_id()) && c.header().seq() > s.last_seq &&
          !finiteCommand(c)) {
        const char* what = c.kind() == COMMAND_SETPOINT ? "setpoint" : "rotor speed";
        spdlog::error("agent {} commanded a non-finite {} at tick {}: a fault, its vehicle goes to failsafe",
                      c.agent_id(), what, sim_.tick());
        reject(c.agent_id(), std::string("non-finite ") + what + " (a fault: the vehicle went to failsafe)");
        s.lost = true;
        sim_.declareLost(static_cast<std::size_t>(index));
        continue;
      }
      std::string why = commandProblem(c, sc_.vehicle.rotor_speed_max);
      if (why.empty() && c.header().seq() <= s.last_seq) why = "sequence number not newer than the last one";
      if (why.empty() && c.tick() > sim_.tick()) why = "answers a tick that has not happened";
      if (!why.empty()) {
        reject(c.agent_id(), why);
        continue;
      }
      s.last_seq = c.header().seq();
      s.last_heard = WallClock::now();
      s.path_version = c.path_version();
      s.trajectory_version = c.trajectory_version();
      s.priority_version = c.priority_version();
      s.status_version = c.status_version();
      s.pose_seq = c.pose_seq();
      if (c.tick() == start_tick_) s.joined = true;
      if (options_.lockstep && c.tick() != sim_.tick()) continue;  // a stale answer to an earlier tick
      s.has_command = true;
      s.command_tick = c.tick();
      s.command_stamp = c.header().stamp();
      s.command.rotor_speed = c.rotor_speed();
      s.command.armed = c.armed();
      s.command.setpoint.reset();
      if (c.kind() == COMMAND_SETPOINT) {
        const Setpoint& p = c.setpoint();
        control::Reference r;
        r.position = toEigen(p.position());
        r.velocity = toEigen(p.velocity());
        r.acceleration = toEigen(p.acceleration());
        r.jerk = toEigen(p.jerk());
        r.yaw = p.yaw();
        r.yaw_rate = p.yaw_rate();
        s.command.setpoint = VehicleCommand::Setpoint{p.time(), r};
      }
    }
  }

  // A new process speaks for agent i (its previous one is gone: it left, or its lease expired): a restart.
  // Its numbering starts again, and its vehicle is handed back to it once the failsafe has landed it.
  void takenOver(std::size_t i) {
    Slot& s = slots_[i];
    const std::uint32_t id = sc_.agents[i].id;
    spdlog::warn(
        "agent {}: a new participant (a restarted process, or a reconnected one) took over the id at "
        "t={:.2f} s (the previous one is gone); {}",
        id, sim_.time(),
        sim_.inMission(i) ? "it flies the vehicle from here"
                          : "its vehicle is handed back to it once the failsafe has landed it");
    s.last_seq = 0;
    s.status_seen = 0;
    s.status_version = 0;
    // The new participant's statuses count from here on (they may have come before its first command: a
    // reconnected one writes its last status again at once); the old one's never will.
    s.pending_status.erase(std::remove_if(s.pending_status.begin(), s.pending_status.end(),
                                          [&](const Slot::PendingStatus& p) { return p.writer != *s.speaker; }),
                           s.pending_status.end());
    s.done = false;
    s.rejoining = true;
    event({{"t", sim_.time()}, {"kind", "restarted"}, {"agent", id}});
    if (std::find(restarted_.begin(), restarted_.end(), id) == restarted_.end()) restarted_.push_back(id);
  }

  // At the start of a tick (a deterministic point): vehicles of restarted agents that the failsafe has landed
  // rejoin the mission.
  void handBackRestarted() {
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      Slot& s = slots_[i];
      if (!s.rejoining) continue;
      const VehicleMode mode = sim_.state(i).mode;
      if (mode == VehicleMode::kCrashed || sim_.inMission(i)) {
        s.rejoining = false;  // nothing to hand back: crashed for good, or still in the agent's hands
        continue;
      }
      if (!sim_.handBack(i)) continue;  // the failsafe is still flying it
      s.rejoining = false;
      s.lost = false;
      spdlog::warn("agent {}: its vehicle is handed back at t={:.2f} s and rejoins the mission", sc_.agents[i].id,
                   sim_.time());
      event({{"t", sim_.time()}, {"kind", "handed_back"}, {"agent", sc_.agents[i].id}});
    }
  }

  // Status samples take effect in lockstep only up to the version the agent's last accepted command
  // announced, so that the mission's end never depends on when a later sample happens to arrive. Only the
  // statuses of the participant whose commands the world takes count: another one's wait (a new participant
  // of the agent before its first command), or never count (an old or a foreign one; at most kMaxPending).
  void readStatus() {
    constexpr std::size_t kMaxPending = 256;
    for (auto& received : status_r_.takeReceived()) {
      const int index = sim_.indexOf(received.sample.agent_id());
      if (index < 0) {
        spdlog::warn("swarm/status from unknown agent {} ignored", received.sample.agent_id());
        continue;
      }
      auto& pending = slots_[static_cast<std::size_t>(index)].pending_status;
      pending.push_back({received.writer, std::move(received.sample)});
      if (pending.size() > kMaxPending) pending.erase(pending.begin());
    }
    for (Slot& slot : slots_) {
      auto& pending = slot.pending_status;
      std::stable_sort(pending.begin(), pending.end(), [](const Slot::PendingStatus& a, const Slot::PendingStatus& b) {
        return a.status.version() < b.status.version();
      });
      std::vector<Slot::PendingStatus> waiting;
      for (std::size_t i = 0; i < pending.size(); ++i) {
        const Status& st = pending[i].status;
        if (!slot.speaker || pending[i].writer != *slot.speaker) {
          waiting.push_back(std::move(pending[i]));
          continue;
        }
        if (options_.lockstep && st.version() > slot.status_version) {
          waiting.push_back(std::move(pending[i]));
          continue;
        }
        if (st.version() <= slot.status_seen) continue;  // an older sample arriving late
        AgentPlanning p;
        if (!timing(st.mapping(), p.mapping) || !timing(st.frontend(), p.frontend) ||
            !timing(st.backend(), p.backend)) {
          spdlog::warn("swarm/status of agent {} has inconsistent timing statistics; ignored", st.agent_id());
          continue;
        }
        slot.status_seen = st.version();
        recorder_.planning(st.agent_id(), p);
        recorder_.agentDrops(st.agent_id(), {st.rejected_samples(), st.overflowed_samples(), st.refused_writes()});
        slot.done = st.goal_reached() && (st.state() == AGENT_GOAL_REACHED || st.state() == AGENT_LANDED);
      }
      pending = std::move(waiting);
    }
  }

  static bool timing(const StageTiming& in, TimingStats& out) {
    if (!std::isfinite(in.total_ms()) || !std::isfinite(in.max_ms()) || in.total_ms() < 0 || in.max_ms() < 0) {
      return false;
    }
    std::uint64_t sum = 0;
    std::array<std::uint32_t, TimingStats::kBins> bins{};
    for (std::size_t i = 0; i < bins.size(); ++i) {
      bins[i] = in.histogram()[i];
      sum += bins[i];
    }
    if (sum != in.count()) return false;
    out = TimingStats::fromParts(in.count(), in.total_ms(), in.max_ms(), bins);
    return true;
  }

  bool missionComplete(std::string& reason) const {
    bool any_in_mission = false;
    std::size_t left = 0;  // vehicles out of the mission (failsafe, lost)
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      if (!sim_.inMission(i)) {
        ++left;
        continue;
      }
      any_in_mission = true;
      if (!recorder_.reached(sc_.agents[i].id) || !slots_[i].done) return false;
    }
    if (!any_in_mission) {
      reason = "no vehicle is left in the mission";
    } else if (left == 0) {
      reason = "every vehicle reached its goal";
    } else {
      reason = "every vehicle still in the mission reached its goal; " + std::to_string(left) + " left it";
    }
    return true;
  }

  void onCollision(const ContactEpisode& e) {
    recorder_.collision(e);
    CollisionEvent ev;
    ev.agent_id(e.vehicle);
    ev.header().stamp(sim_.time());
    ev.header().seq(++collision_seq_);
    ev.kind(e.kind == ContactEpisode::Kind::kVehicle
                ? COLLISION_INTER_AGENT
                : (e.kind == ContactEpisode::Kind::kGround ? COLLISION_GROUND : COLLISION_OBSTACLE));
    ev.other_agent_id(e.other_vehicle);
    ev.obstacle_index(static_cast<std::uint32_t>(e.obstacle_index));
    ev.position(toIdl(e.position));
    ev.relative_speed(e.relative_speed);
    sent(collision_w_.write(ev), "swarm/collision");
    const char* kind = e.kind == ContactEpisode::Kind::kVehicle  ? "inter_agent"
                       : e.kind == ContactEpisode::Kind::kGround ? "ground"
                                                                 : "obstacle";
    nlohmann::json j = {{"t", sim_.time()},
                        {"kind", kind},
                        {"agent", e.vehicle},
                        {"position", {e.position.x(), e.position.y(), e.position.z()}},
                        {"relative_speed_mps", e.relative_speed}};
    if (e.kind == ContactEpisode::Kind::kVehicle) j["other_agent"] = e.other_vehicle;
    if (e.kind == ContactEpisode::Kind::kObstacle) j["obstacle"] = sc_.obstacles[e.obstacle_index].describe();
    if (e.kind == ContactEpisode::Kind::kObstacle) j["obstacle_index"] = e.obstacle_index;
    event(j);
    spdlog::warn("collision at t={:.2f} s: agent {} {} ({:.2f} m/s)", sim_.time(), e.vehicle, kind, e.relative_speed);
  }

  void recordTick() {
    std::vector<VehicleState> states;
    states.reserve(sim_.vehicleCount());
    for (std::size_t i = 0; i < sim_.vehicleCount(); ++i) states.push_back(sim_.state(i));
    recorder_.record(sim_.time(), states);
    for (const VehicleState& s : states) writeGroundTruthRow(gt_log_, sim_.time(), s);
    // On disk before this tick's clock goes out: a world started with --resume continues from the last tick
    // in the log, which is then never behind what the agents have seen.
    std::fflush(gt_log_);
  }

  void castScansIfDue() {
    if (!sim_.scanDue()) return;
    for (std::size_t i = 0; i < sim_.vehicleCount(); ++i) {
      if (sim_.state(i).mode == VehicleMode::kCrashed) continue;
      LidarScanData data;
      sim_.scan(i, data);
      LidarScan& s = scans_[i];
      s.agent_id(data.agent_id);
      s.header().stamp(data.stamp);
      s.header().seq(data.seq);
      s.sensor_position(toIdl(data.sensor_position));
      s.sensor_orientation(toIdl(data.sensor_orientation));
      s.channels(static_cast<std::uint32_t>(data.channels));
      s.azimuth_count(static_cast<std::uint32_t>(data.azimuth_count));
      s.elevation_min(data.elevation_min);
      s.elevation_max(data.elevation_max);
      s.azimuth_step(data.azimuth_step);
      s.range_min(data.range_min);
      s.range_max(data.range_max);
      s.ranges() = std::move(data.ranges);
      s.points().resize(data.points.size());
      for (std::size_t k = 0; k < data.points.size(); ++k) {
        s.points()[k].x(data.points[k].x());
        s.points()[k].y(data.points[k].y());
        s.points()[k].z(data.points[k].z());
      }
      slots_[i].scan_seq = data.seq;
      scans_fresh_ = true;
    }
  }

  // Ground truth and due scans of the current tick, then the clock that lists them.
  void publishTick(MissionPhase phase) {
    if (phase == PHASE_RUNNING) castScansIfDue();
    const double t = sim_.time();
    // The watchers' copy (swarm/fleet) every fleet period of sim time, and whenever tick 0 is repeated.
    const auto fleet_every = static_cast<std::uint64_t>(std::max(1L, std::lround(kFleetPeriodS / sim_.dt())));
    const bool fleet_due = phase != PHASE_RUNNING || sim_.tick() % fleet_every == 0;
    fleet_.vehicles().clear();
    for (std::size_t i = 0; i < sim_.vehicleCount(); ++i) {
      const VehicleState s = sim_.state(i);
      GroundTruth g;
      g.agent_id(s.id);
      g.header().stamp(t);
      g.header().seq(++ground_truth_seq_);
      g.position(toIdl(s.position));
      g.velocity(toIdl(s.velocity));
      g.acceleration(toIdl(s.acceleration));
      g.orientation(toIdl(s.orientation));
      g.angular_velocity(toIdl(s.angular_velocity));
      g.rotor_speed(s.rotor_speed);
      g.state(toIdl(s.mode));
      g.command_stamp(slots_[i].applied_stamp);
      sent(own_[i]->ground_truth.write(g), "swarm/ground_truth");
      if (fleet_due) fleet_.vehicles().push_back(g);
    }
    if (fleet_due) {
      fleet_.header().stamp(t);
      fleet_.header().seq(fleet_.header().seq() + 1);
      fleet_.tick(sim_.tick());
      sent(fleet_w_.write(fleet_), "swarm/fleet");
    }
    // Scans go out once when cast; while waiting for agents they are repeated for late joiners.
    if (scans_fresh_ || phase == PHASE_WAITING) {
      for (std::size_t i = 0; i < scans_.size(); ++i) {
        if (scans_[i].header().seq() > 0) sent(own_[i]->lidar.write(scans_[i]), "swarm/lidar");
      }
      scans_fresh_ = false;
    }
    Clock c;
    c.agent_id(0);
    c.header().stamp(t);
    c.header().seq(++clock_seq_);
    c.tick(sim_.tick());
    c.dt(sim_.dt());
    c.mode(options_.lockstep ? CLOCK_MODE_LOCKSTEP : CLOCK_MODE_REALTIME);
    c.realtime_factor(options_.lockstep ? 0.0 : options_.realtime_factor);
    c.phase(phase);
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      AgentTick a;
      a.agent_id(sc_.agents[i].id);
      a.live(!slots_[i].lost && sim_.inMission(i));
      a.scan_seq(slots_[i].scan_seq);
      a.path_version(slots_[i].path_version);
      a.trajectory_version(slots_[i].trajectory_version);
      a.priority_version(slots_[i].priority_version);
      a.status_version(slots_[i].status_version);
      a.pose_seq(slots_[i].pose_seq);
      c.agents().push_back(a);
    }
    sent(clock_w_.write(c), "swarm/clock");
  }

  // Counts a write the middleware refused (the report's world_drops); the first few are logged.
  void sent(bool ok, const char* topic) {
    if (ok) return;
    if (++refused_writes_ <= 10) spdlog::warn("{}: the middleware refused a sample (#{})", topic, refused_writes_);
  }

  void logProgress(WallClock::time_point run_start, double start_time) {
    int at_goal = 0;
    for (const AgentSpec& a : sc_.agents) at_goal += recorder_.reached(a.id) ? 1 : 0;
    const double wall = seconds(WallClock::now() - run_start);
    spdlog::info("t={:.1f} s  at goal {}/{}  real-time factor {:.1f}", sim_.time(), at_goal, sc_.agents.size(),
                 wall > 0 ? (sim_.time() - start_time) / wall : 0.0);
  }

  // Realtime: how far behind its schedule the world may be and still catch up (five ticks at 100 Hz).
  static constexpr std::chrono::milliseconds kMaxCatchUp{50};

  const Scenario& sc_;
  WorldOptions options_;
  double slipped_s_ = 0.0;  // realtime: wall time the world fell behind beyond kMaxCatchUp, in all
  double timeout_s_ = 0.0;
  WorldSim sim_;
  MissionRecorder recorder_;
  dds::Participant participant_;
  dds::Writer<Clock> clock_w_;
  struct OwnWriters {
    OwnWriters(dds::Participant& p, std::uint32_t id)
        : ground_truth(p, dds::TopicTraits<GroundTruth>::kTopic, dds::agentPartition(id)),
          lidar(p, dds::TopicTraits<LidarScan>::kTopic, dds::agentPartition(id)) {}
    dds::Writer<GroundTruth> ground_truth;
    dds::Writer<LidarScan> lidar;
  };
  std::vector<std::unique_ptr<OwnWriters>> own_;  // by agent index
  dds::Writer<CollisionEvent> collision_w_;
  dds::Writer<WorldDescription> world_w_;  // swarm/world, for watchers: written once, latched
  dds::Writer<FleetTruth> fleet_w_;        // swarm/fleet, for watchers
  FleetTruth fleet_;                       // its sample, kept to reuse the vehicles' storage
  static constexpr double kFleetPeriodS = 0.05;
  Wakeup wakeup_;
  dds::Reader<ControlCommand> command_r_;
  std::map<std::uint32_t, std::uint64_t> command_intruders_;  // counted so far, by agent id
  std::map<std::uint32_t, std::uint64_t> command_unknown_;    // refused by the agent id filter, counted so far
  std::map<std::uint32_t, std::uint64_t> command_foreign_;    // under another agent's writer, counted so far
  std::uint64_t command_malformed_ = 0;                       // counted so far
  std::uint64_t refused_writes_ = 0;
  dds::Reader<Status> status_r_;
  std::vector<Slot> slots_;
  std::vector<LidarScan> scans_;
  bool scans_fresh_ = false;
  std::uint64_t clock_seq_ = 0, ground_truth_seq_ = 0, collision_seq_ = 0;
  nlohmann::json events_ = nlohmann::json::array();
  std::vector<std::uint32_t> restarted_;  // agents whose id a new process took over
  std::FILE* gt_log_ = nullptr;
  std::FILE* events_log_ = nullptr;
  std::uint64_t start_tick_ = 0;  // the tick agents join at: 0, or where a resumed mission goes on
};

}  // namespace

WorldExit runWorld(const Scenario& scenario, const dds::DdsOptions& dds, const WorldOptions& options,
                   const std::atomic<bool>& stop) {
  WorldNode node(scenario, dds, options);
  return node.run(stop);
}

}  // namespace swarm::sim
