// swarm-agent: one quadrotor. Wires the agent's core (agent/core: perception, planning, state machine,
// controller; no DDS) to its DDS boundary (agent/node/agent_link): every tick of the world's clock, the link
// hands the core what the tick depends on and publishes what the core answers. With --replay it re-runs one
// agent's core offline from a recording instead (agent/replay), and says where it differs from the recording.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <sys/resource.h>

#include <atomic>
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "agent/core/agent_core.hpp"
#include "agent/node/agent_link.hpp"
#include "agent/replay/replay.hpp"
#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/log/log.hpp"
#include "common/scenario/reference_file.hpp"
#include "common/scenario/scenario.hpp"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

double processCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// swarm-agent --replay: exit 0 when every output matched the recording, 1 at a divergence, 2 for a bad file.
int replay(const std::string& file, const swarm::agent::ReplayOptions& options) {
  const swarm::agent::ReplayResult r = swarm::agent::replayAgent(file, options);
  if (!r.note.empty()) spdlog::warn("{}", r.note);
  if (!r.stalled.empty()) spdlog::warn("{}", r.stalled);
  if (r.unrecorded > 0) {
    spdlog::warn("{} replayed samples were not compared: the recorder had not received them (it started after the "
                 "agent)",
                 r.unrecorded);
  }
  std::string matched;
  for (const auto& [topic, n] : r.matched) matched += (matched.empty() ? "" : ", ") + std::to_string(n) + " " + topic;
  if (r.dumped) spdlog::info("tick {}: the planner's internals are in {}", r.dump_tick, options.dump_file);
  if (r.divergence) {
    const swarm::agent::Divergence& d = *r.divergence;
    std::printf("agent %u diverges at tick %llu (t = %.3f s): %s %s: recorded %s, replayed %s\n", options.id,
                static_cast<unsigned long long>(d.tick), d.time, d.topic.c_str(), d.field.c_str(), d.recorded.c_str(),
                d.replayed.c_str());
    std::printf("before it, %s matched byte for byte\n", matched.empty() ? "nothing" : matched.c_str());
    return 1;
  }
  std::printf("agent %u: %llu ticks replayed, every output identical to the recording (%s)%s\n", options.id,
              static_cast<unsigned long long>(r.ticks), matched.c_str(),
              r.lockstep ? "" : " (a realtime recording: exactness was not expected)");
  return 0;
}

// The command line.
struct AgentArgs {
  std::string scenario_file, reference_file, out_dir, log_level = "info";
  std::uint32_t id = 0;
  swarm::dds::DdsFlags dds_flags;
  std::string replay_file, planner_override, dump_out;
  std::optional<double> dump_tick;
  std::string command = "auto";
  bool command_given = false;
  std::string fault;
};

// The arguments, or the status to exit with now (0 after --help, 2 for a bad command line).
std::optional<AgentArgs> parseAgentArgs(int argc, char** argv, int& exit_code) {
  CLI::App app("swarm-agent: one quadrotor of a skyswarm mission (mapping, planning, control)");
  AgentArgs a;
  auto* scenario_opt =
      app.add_option("--scenario", a.scenario_file, "scenario YAML file, or a shipped scenario by name (forest-3)");
  app.add_option("--id", a.id, "this agent's id in the scenario")->required();
  auto* replay_opt = app.add_option("--replay", a.replay_file,
                                    "re-run this agent offline from a recording (swarm-launch --record), with no world "
                                    "and no DDS, and compare every output with the recorded one: exit 0 when all "
                                    "match, 1 at the first divergence (printed), 2 for a bad file")
                         ->check(CLI::ExistingFile)
                         ->excludes(scenario_opt);
  app.add_option("--planner", a.planner_override,
                 "with --replay: planner parameters over the recorded scenario's, as YAML (\"{lambda_c: 10}\") or a "
                 "file holding such a mapping (a what-if run)")
      ->needs(replay_opt);
  app.add_option("--dump-tick", a.dump_tick,
                 "with --replay: write the planner's internals (RRT tree, guidance, min-snap, optimiser iterations, "
                 "cost terms) at the first back-end run at or after this sim time [s] to --dump-out")
      ->needs(replay_opt);
  app.add_option("--dump-out", a.dump_out, "with --dump-tick: the JSON file (default tick-agent-K.json)");
  app.add_option("--reference", a.reference_file,
                 "fly this B-spline (JSON, see common/scenario/reference_file.hpp) instead of planning; the "
                 "front end still plans and shares paths");
  app.add_option("--out", a.out_dir, "write this agent's maps here at the end (map3d-agent-K.bt, grid2d-agent-K.png)");
  app.add_option("--log-level", a.log_level, "trace, debug, info, warn, error");
  app.add_option("--command", a.command,
                 "what the agent commands: auto (the default: rotor speeds in lockstep, setpoints in realtime), "
                 "rotor-speeds (its controller closes every loop over DDS) or setpoints (position to jerk and yaw, "
                 "tracked by the controller next to the vehicle, as a PX4 offboard setpoint)")
      ->check(CLI::IsMember({"auto", "rotor-speeds", "setpoints"}));
  app.add_option("--inject-fault", a.fault,
                 "fault injection for tests: silent-trajectories@T stops sharing trajectories from sim time T "
                 "(poses, paths and the flight go on)");
  a.dds_flags.addTo(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    exit_code = app.exit(e) == 0 ? 0 : 2;
    return std::nullopt;
  }
  if (a.replay_file.empty() && a.scenario_file.empty()) {
    std::fprintf(stderr, "--scenario is required (or --replay FILE)\n");
    exit_code = 2;
    return std::nullopt;
  }
  a.command_given = app.count("--command") > 0;
  return a;
}

// (CLI11 has checked the name.)
swarm::agent::AgentCore::CommandMode commandMode(const std::string& command) {
  return swarm::agent::AgentCore::commandModeNamed(command).value_or(swarm::agent::AgentCore::CommandMode::kAuto);
}

// swarm-agent --replay: 0 when every output matched the recording, 1 at a divergence, 2 for a bad file.
int replayFromArgs(const AgentArgs& a) {
  swarm::log::init("swarm-agent-" + std::to_string(a.id) + "-replay", a.log_level);
  try {
    swarm::agent::ReplayOptions options;
    options.id = a.id;
    options.planner = a.planner_override;
    options.dump_time = a.dump_tick;
    options.dump_file = a.dump_out.empty() ? "tick-agent-" + std::to_string(a.id) + ".json" : a.dump_out;
    if (a.command_given) {
      options.command_given = true;
      options.command = commandMode(a.command);
    }
    if (!a.reference_file.empty()) options.reference = swarm::loadReferenceFile(a.reference_file);
    return replay(a.replay_file, options);
  } catch (const swarm::agent::ReplayInputError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const swarm::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

// --inject-fault silent-trajectories@T: the sim time from which no trajectory is shared (infinity without it).
// Throws std::invalid_argument.
double silentTrajectoriesFrom(const std::string& fault) {
  if (fault.empty()) return std::numeric_limits<double>::infinity();
  const std::string kind = "silent-trajectories@";
  char* end = nullptr;
  const double t = fault.rfind(kind, 0) == 0 ? std::strtod(fault.c_str() + kind.size(), &end) : NAN;
  if (!std::isfinite(t) || end == nullptr || end == fault.c_str() + kind.size() || *end != '\0') {
    throw std::invalid_argument("--inject-fault " + fault +
                                ": expected silent-trajectories@T with T a sim time in seconds");
  }
  spdlog::warn("fault injection: no swarm/trajectory from t = {} s", t);
  return t;
}

// One agent of a mission, tick by tick until the world ends it: 0, 1 when the world is gone or something failed,
// 2 for bad input.
int fly(const AgentArgs& a) {
  swarm::terminateWithLauncher();
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    swarm::log::init("swarm-agent-" + std::to_string(a.id), a.log_level);
    const swarm::Scenario sc = swarm::loadScenarioFile(swarm::resolveScenario(a.scenario_file));
    const swarm::AgentSpec* me = sc.findAgent(a.id);
    if (me == nullptr) {
      spdlog::error("{}: agents: no agent with id {}", a.scenario_file, a.id);
      return 2;
    }
    const double silent_trajectories_from = silentTrajectoriesFrom(a.fault);
    std::optional<swarm::UniformBSpline> reference;
    if (!a.reference_file.empty()) reference = swarm::loadReferenceFile(a.reference_file);
    const swarm::dds::DdsOptions dds = a.dds_flags.finish();
    swarm::agent::AgentLink link(dds, a.id, sc);
    swarm::agent::AgentCore core(sc, a.id, std::move(reference));
    core.commandMode(commandMode(a.command));
    spdlog::info("agent {} up: start [{:.1f}, {:.1f}, {:.1f}] goal [{:.1f}, {:.1f}, {:.1f}], DDS domain {}", a.id,
                 me->start.x(), me->start.y(), me->start.z(), me->goal.x(), me->goal.y(), me->goal.z(), dds.domain);

    swarm::agent::TickInput in;
    std::uint64_t ticks = 0;
    // Before the first tick an agent waits for the world as long as the world waits for its agents (a large
    // swarm takes a while to discover itself); after it, 30 s of silence mean the world is gone.
    const auto first_wait = std::chrono::seconds(static_cast<long>(std::ceil(std::max(30.0, sc.world.start_timeout_s))));
    while (!g_stop) {
      const auto got = link.waitTick(ticks == 0 ? first_wait : std::chrono::seconds(30), in);
      if (got == swarm::agent::TickStatus::kEnded) {
        spdlog::info("the world ended the mission; exiting");
        break;
      }
      if (got == swarm::agent::TickStatus::kTimeout) {
        if (g_stop) break;
        spdlog::error("no clock from the world for {} s; giving up",
                      ticks == 0 ? static_cast<long>(first_wait.count()) : 30L);
        return 1;
      }
      swarm::agent::TickOutput out = core.step(in);
      if (in.time >= silent_trajectories_from) out.trajectory.reset();
      link.answer(in, out);
      ++ticks;
    }
    if (!a.out_dir.empty()) {
      try {
        core.saveMaps(a.out_dir);
      } catch (const std::exception& e) {
        spdlog::error("could not write the maps: {}", e.what());
      }
    }
    for (const std::string& line : core.summary()) spdlog::info("{}", line);
    if (link.reconnects() > 0) {
      spdlog::info("DDS participant made anew {} time(s): peers had dropped it", link.reconnects());
    }
    spdlog::info("whole process {:.3f} ms of CPU per tick (DDS threads included); {} samples rejected",
                 ticks > 0 ? 1e3 * processCpuSeconds() / static_cast<double>(ticks) : 0.0, link.rejectedSamples());
    return 0;
  } catch (const swarm::ScenarioError& e) {  // bad input: exit 2
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {  // a bad flag or file (DDS options, a reference file, a fault)
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {  // anything else failed: not the input's fault
    spdlog::error("{}", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  int exit_code = 0;
  const std::optional<AgentArgs> args = parseAgentArgs(argc, argv, exit_code);
  if (!args) return exit_code;
  return args->replay_file.empty() ? fly(*args) : replayFromArgs(*args);
}
