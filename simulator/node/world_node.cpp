#include "simulator/node/world_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>
#include <optional>
#include <thread>

#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"
#include "simulator/core/command_check.hpp"
#include "simulator/core/mission_files.hpp"
#include "simulator/core/world_core.hpp"
#include "simulator/core/world_samples.hpp"
#include "simulator/node/world_description.hpp"

namespace swarm::sim {
namespace {

// The loop's Wakeup channels: what a waiting loop sleeps for.
constexpr int kCommandChannel = 1;
constexpr int kStatusChannel = 2;

using WallClock = std::chrono::steady_clock;

double seconds(WallClock::duration d) { return std::chrono::duration<double>(d).count(); }

ProcessId processOf(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
  ProcessId id;
  std::memcpy(id.data(), prefix.value, id.size());
  return id;
}

std::optional<ResumePoint> resumePoint(const Scenario& sc, const WorldOptions& options) {
  if (!options.resume) return std::nullopt;
  const std::string gt_path = MissionFiles::groundTruthPath(options.out_dir);
  ResumePoint point = readResumePoint(gt_path, MissionFiles::eventsPath(options.out_dir), sc);
  spdlog::warn("resuming from {}", gt_path);
  return point;
}

// The world's DDS link: feeds the core (world_core.hpp) what its readers receive, writes what each tick shares
// (world_samples.hpp), and schedules the ticks: in lockstep each once every agent has answered the one before,
// in realtime on the wall clock.
class WorldNode {
 public:
  WorldNode(const Scenario& sc, const dds::DdsOptions& dds_options, const WorldOptions& options)
      : sc_(sc),
        options_(options),
        resume_(resumePoint(sc, options)),
        files_(options.out_dir, resume_ ? &*resume_ : nullptr),
        core_(sc, {options.lockstep, options.timeout_s}, &files_, resume_ ? &*resume_ : nullptr),
        samples_(options.lockstep, options.realtime_factor),
        participant_(dds_options.forAgents(sc.agentIds()).as(dds::kWorldIdentity), "swarm-world"),
        clock_w_(participant_),
        collision_w_(participant_),
        world_w_(participant_),
        fleet_w_(participant_),
        // Each agent id is its first process's (dds::WriterPin): a second one's samples are dropped and counted.
        // In realtime best effort: a lost command must not hold back the ones after it.
        // Only a well-formed command under a scenario id claims that id (garbage sent before the agent started
        // must not lock the agent out).
        command_r_(participant_,
                   {65536, std::nullopt, "", &wakeup_, "", options.lockstep ? "" : "swarm/control/realtime",
                    dds::WriterPin::kPerKey, kCommandChannel},
                   [this](const ControlCommand& c) {
                     return sc_.findAgent(c.agent_id()) != nullptr &&
                            commandProblem(c, sc_.vehicle.rotor_speed_max).empty();
                   }),
        status_r_(participant_, {4096, std::nullopt, "", &wakeup_, "", "", dds::WriterPin::kAny, kStatusChannel}) {
    files_.writeWorld(sc, core_.recorder());
    // Each vehicle's ground truth and scans go to its own partition: over the wire, agent K receives only its
    // own (a scan is ~50-100 kB, 10 Hz; every agent receiving every scan cost N times the lidar bandwidth).
    for (const AgentSpec& a : sc.agents) own_.push_back(std::make_unique<OwnWriters>(participant_, a.id));
    sent(world_w_.write(describeWorld(sc)), "swarm/world");
  }

  WorldExit run(const std::atomic<bool>& stop) {
    const auto wall_start = WallClock::now();
    if (!waitForAgents(stop)) return WorldExit::kCouldNotStart;
    if (options_.resume) {
      spdlog::info("the agents answered; mission '{}' goes on at t={:.2f} s ({} clock)", sc_.name, core_.time(),
                   clockName());
    } else {
      spdlog::info("all {} agents joined; mission '{}' starts ({} clock)", sc_.agents.size(), sc_.name, clockName());
    }
    const auto run_start = WallClock::now();
    auto schedule = run_start;               // realtime: the wall time of start_time, moved on when the world slips
    const double start_time = core_.time();  // 0, or where a resumed mission goes on
    WorldCore::End end;
    double next_progress = 5.0;
    auto tick_start = WallClock::now();
    while (true) {
      const WorldCore::StepResult step = core_.step();
      for (const ContactEpisode& e : step.collisions) {
        sent(collision_w_.write(samples_.collision(e, core_.time())), "swarm/collision");
      }
      intake();
      if (stop) {
        end = {"stopped by a signal", false};
        break;
      }
      if (step.end) {
        end = *step.end;
        break;
      }
      if (core_.time() >= next_progress) {
        next_progress += 5.0;
        logProgress(run_start, start_time);
      }
      const bool scan_tick = core_.scanTick();
      publishTick(PHASE_RUNNING);
      if (options_.lockstep) {
        const auto sent = WallClock::now();
        waitForAnswers(stop);
        const auto answered = WallClock::now();
        // Where a lockstep tick's wall time goes: the world's own share (applying commands, stepping, recording,
        // casting the due scans, publishing) and the wait for the agents' answers, on scan ticks and others.
        core_.recorder().lockstepTick(1e3 * seconds(sent - tick_start), scan_tick, 1e3 * seconds(answered - sent));
        tick_start = answered;
      } else {
        sleepUntilDue(schedule, start_time);
        intake();
      }
    }
    const auto run_end = WallClock::now();  // before the wait for the end's acknowledgments
    if (slipped_s_ > 0.0) spdlog::info("the world let sim time slip by {:.2f} s of wall time in all", slipped_s_);
    publishTick(PHASE_ENDED);
    clock_w_.waitForAcknowledgments(1.0);
    MissionRecorder::Context ctx;
    ctx.clock = clockName();
    ctx.secure = participant_.options().secure();
    ctx.scenario_file = options_.scenario_file;
    ctx.qos_file = participant_.options().qos_file;
    ctx.sim_time_s = core_.time();
    ctx.wall_time_s = seconds(WallClock::now() - wall_start);
    ctx.run_wall_time_s = seconds(run_end - run_start);
    ctx.start_sim_s = start_time;
    if (!options_.lockstep) {
      ctx.sim_time_slipped_s = slipped_s_ * options_.realtime_factor;
      ctx.max_tick_lateness_ms = 1e3 * max_lateness_s_;
    }
    ctx.timed_out = end.timed_out;
    ctx.end_reason = end.reason;
    core_.recorder().worldDrops({0, command_r_.overflowed() + status_r_.overflowed(), refused_writes_});
    writeJson(options_.out_dir + "/report.json", core_.report(ctx));
    const bool ok = core_.success() && end.reason != "stopped by a signal";
    spdlog::info("mission ended ({}): {}; sim {:.2f} s, wall {:.2f} s; report in {}/report.json", end.reason,
                 ok ? "success" : "failed", ctx.sim_time_s, ctx.wall_time_s, options_.out_dir);
    return ok ? WorldExit::kSuccess : WorldExit::kMissionFailed;
  }

 private:
  const char* clockName() const { return options_.lockstep ? "lockstep" : "realtime"; }

  // The waiting phase: republish the first tick (0, or a resumed mission's) until every agent answered it.
  bool waitForAgents(const std::atomic<bool>& stop) {
    const auto deadline = WallClock::now() + std::chrono::duration_cast<WallClock::duration>(
                                                 std::chrono::duration<double>(sc_.world.start_timeout_s));
    while (true) {
      publishTick(PHASE_WAITING);
      wakeup_.waitFor(
          [&] {
            intake();
            return core_.allJoined();
          },
          std::chrono::milliseconds(200));
      intake();
      // An agent that answered counts only while its command writer is still matched: one whose participant
      // this world dropped (no announcement within its lease) must answer again, over a connection that
      // works, before the mission starts without it.
      for (const AgentSpec& a : sc_.agents) {
        if (!command_r_.pinned(a.id)) core_.participantGone(a.id);
      }
      if (core_.allJoined()) return true;
      if (stop) {
        spdlog::error("stopped while waiting for agents");
        return false;
      }
      if (WallClock::now() > deadline) {
        reportNotJoined();
        return false;
      }
    }
  }

  // Why the mission could not start: how far discovery got with each agent that did not join, to tell a
  // process that never came from one that is not matched. Logged, and written to start_failure.json.
  void reportNotJoined() {
    const std::vector<std::uint32_t> missing = core_.notJoined();
    std::string ids;
    for (std::uint32_t id : missing) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    const std::string why = "agents " + ids + " did not join within " + fmt::format("{}", sc_.world.start_timeout_s) +
                            " s (world.start_timeout_s)";
    spdlog::error("{}", why);
    nlohmann::json record = {{"scenario", sc_.name}, {"reason", why}, {"not_joined", nlohmann::json::array()}};
    for (std::uint32_t id : missing) {
      const std::size_t i = static_cast<std::size_t>(core_.indexOf(id));
      const int readers = own_[i]->ground_truth.matchedReaders();
      const int scan_readers = own_[i]->lidar.matchedReaders();
      const std::uint64_t last_seq = commands_seen_[id];
      spdlog::error("agent {}: its ground truth has {} reader(s) matched, its scans {}; commands from it: {}{}", id,
                    readers, scan_readers,
                    last_seq == 0 ? std::string("none") : "up to seq " + std::to_string(last_seq),
                    readers > 0 && last_seq == 0
                        ? " (it is there: an agent answers once it hears every peer, its log says whom it waits for)"
                        : "");
      record["not_joined"].push_back({{"agent", id},
                                      {"ground_truth_readers", readers},
                                      {"scan_readers", scan_readers},
                                      {"last_command_seq", last_seq}});
    }
    spdlog::error("the command reader has {} writer(s) matched, the status reader {}", command_r_.matchedWriters(),
                  status_r_.matchedWriters());
    record["command_writers"] = command_r_.matchedWriters();
    record["status_writers"] = status_r_.matchedWriters();
    try {
      writeJson(MissionFiles::startFailurePath(options_.out_dir), record);
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
    }
  }

  // Lockstep: wait until every agent still flying answered the current tick, and the world holds the status
  // version that answer announced (the mission's end depends on it); past lost_agent_timeout_s the silent
  // agents are lost.
  void waitForAnswers(const std::atomic<bool>& stop) {
    const auto timeout = std::chrono::duration<double>(sc_.world.lost_agent_timeout_s);
    const auto start = WallClock::now();
    // Sleeps until as many commands (or statuses) have come as are missing: one wake-up per tick, not one per agent.
    auto all = [&](int& channel, std::uint64_t& samples) {
      intake();
      const WorldCore::Missing m = core_.missing();
      channel = m.commands > 0 ? kCommandChannel : kStatusChannel;
      samples = m.commands > 0 ? m.commands : m.statuses;
      return m.none();
    };
    int channel = 0;
    std::uint64_t samples = 0;
    while (!all(channel, samples)) {
      if (stop) return;
      wakeup_.waitFor(all, std::chrono::milliseconds(100));
      if (WallClock::now() - start > timeout) {
        core_.answersOverdue();
        return;
      }
    }
  }

  // Realtime: sleep until the current tick is due. A world that fell behind (a loaded host) catches up by
  // kMaxCatchUp at most, and lets sim time slip beyond that: racing through a backlog of ticks would run the
  // clock faster than R x wall time, the agents could not answer in time, and every vehicle would fail safe for
  // the world's own stall.
  void sleepUntilDue(WallClock::time_point& schedule, double start_time) {
    const double wall_target = (core_.time() - start_time) / options_.realtime_factor;
    auto due = schedule + std::chrono::duration_cast<WallClock::duration>(std::chrono::duration<double>(wall_target));
    const auto behind = WallClock::now() - due;
    max_lateness_s_ = std::max(max_lateness_s_, seconds(behind));
    if (behind > kMaxCatchUp) {
      schedule += behind - kMaxCatchUp;
      due += behind - kMaxCatchUp;
      if (slipped_s_ == 0.0) {
        spdlog::warn(
            "t={:.2f} s: the world fell {:.0f} ms behind real time; sim time slips instead of racing to catch up",
            core_.time(), seconds(behind) * 1e3);
      }
      slipped_s_ += seconds(behind - kMaxCatchUp);
    }
    std::this_thread::sleep_until(due);
  }

  // Everything the readers hold goes to the core, in arrival order, with what the readers refused before.
  void intake() {
    for (std::uint64_t n = command_r_.malformed(); command_malformed_ < n; ++command_malformed_) {
      core_.refuse(0, "a sample that does not decode");
    }
    countRefused(command_r_.intruders(), command_intruders_, "a second process speaking for the agent id");
    countRefused(command_r_.unknownIds(), command_unknown_, "unknown agent id");
    countRefused(command_r_.foreign(), command_foreign_, "written in another agent's partition");
    for (auto& received : command_r_.takeReceived()) {
      const std::uint32_t id = received.sample.agent_id();
      if (core_.indexOf(id) >= 0) commands_seen_[id] = std::max(commands_seen_[id], received.sample.header().seq());
      core_.command({std::move(received.sample), received.owners, processOf(received.writer), !command_r_.pinned(id)});
    }
    for (auto& received : status_r_.takeReceived()) {
      core_.status({std::move(received.sample), processOf(received.writer)});
    }
  }

  void countRefused(const std::map<std::uint32_t, std::uint64_t>& counts, std::map<std::uint32_t, std::uint64_t>& seen,
                    const char* reason) {
    for (const auto& [id, n] : counts) {
      for (std::uint64_t& k = seen[id]; k < n; ++k) core_.refuse(id, reason);
    }
  }

  // The current tick's ground truth and scans, then the clock that lists them; the watchers' copy (swarm/fleet)
  // every fleet period of sim time, and whenever tick 0 is repeated.
  void publishTick(MissionPhase phase) {
    const TickSamples& tick = samples_.tick(core_, phase);
    for (std::size_t i = 0; i < tick.ground_truth.size(); ++i) {
      sent(own_[i]->ground_truth.write(tick.ground_truth[i]), "swarm/ground_truth");
    }
    const auto fleet_every = static_cast<std::uint64_t>(std::max(1L, std::lround(kFleetPeriodS / core_.dt())));
    if (phase != PHASE_RUNNING || core_.tick() % fleet_every == 0) {
      fleet_.vehicles() = tick.ground_truth;
      fleet_.header().stamp(core_.time());
      fleet_.header().seq(fleet_.header().seq() + 1);
      fleet_.tick(core_.tick());
      sent(fleet_w_.write(fleet_), "swarm/fleet");
    }
    for (const LidarScan* s : tick.scans) {
      sent(own_[static_cast<std::size_t>(core_.indexOf(s->agent_id()))]->lidar.write(*s), "swarm/lidar");
    }
    sent(clock_w_.write(tick.clock), "swarm/clock");
  }

  // Counts a write the middleware refused (the report's world_drops); the first few are logged.
  void sent(bool ok, const char* topic) {
    if (ok) return;
    if (++refused_writes_ <= 10) spdlog::warn("{}: the middleware refused a sample (#{})", topic, refused_writes_);
  }

  void logProgress(WallClock::time_point run_start, double start_time) {
    int at_goal = 0;
    for (const AgentSpec& a : sc_.agents) at_goal += core_.recorder().reached(a.id) ? 1 : 0;
    const double wall = seconds(WallClock::now() - run_start);
    spdlog::info("t={:.1f} s  at goal {}/{}  real-time factor {:.1f}", core_.time(), at_goal, sc_.agents.size(),
                 wall > 0 ? (core_.time() - start_time) / wall : 0.0);
  }

  // Realtime: how far behind its schedule the world may be and still catch up (five ticks at 100 Hz).
  static constexpr std::chrono::milliseconds kMaxCatchUp{50};
  static constexpr double kFleetPeriodS = 0.05;

  const Scenario& sc_;
  WorldOptions options_;
  std::optional<ResumePoint> resume_;
  MissionFiles files_;
  WorldCore core_;
  WorldSamples samples_;
  double slipped_s_ = 0.0;       // realtime: wall time the world fell behind beyond kMaxCatchUp, in all
  double max_lateness_s_ = 0.0;  // realtime: the latest a tick was ready after its due time [s of wall time]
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
  Wakeup wakeup_;
  dds::Reader<ControlCommand> command_r_;
  std::map<std::uint32_t, std::uint64_t> command_intruders_;  // counted so far, by agent id
  std::map<std::uint32_t, std::uint64_t> command_unknown_;    // refused by the agent id filter, counted so far
  std::map<std::uint32_t, std::uint64_t> command_foreign_;    // under another agent's writer, counted so far
  std::map<std::uint32_t, std::uint64_t> commands_seen_;      // the highest seq received, by agent id (the log)
  std::uint64_t command_malformed_ = 0;                       // counted so far
  std::uint64_t refused_writes_ = 0;
  dds::Reader<Status> status_r_;
};

}  // namespace

WorldExit runWorld(const Scenario& scenario, const dds::DdsOptions& dds, const WorldOptions& options,
                   const std::atomic<bool>& stop) {
  WorldNode node(scenario, dds, options);
  return node.run(stop);
}

}  // namespace swarm::sim
