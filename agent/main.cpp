// swarm-agent: one quadrotor. Wires the agent's core (agent/core: perception, planning, state machine,
// controller; no DDS) to its DDS boundary (agent/node/agent_link): every tick of the world's clock, the link
// hands the core what the tick depends on and publishes what the core answers.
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

#include "agent/core/agent_core.hpp"
#include "agent/mission/reference_file.hpp"
#include "agent/node/agent_link.hpp"
#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/log/log.hpp"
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("swarm-agent: one quadrotor of a skyswarm mission (mapping, planning, control)");
  std::string scenario_file, reference_file, out_dir, log_level = "info";
  std::uint32_t id = 0;
  swarm::dds::DdsFlags dds_flags;
  app.add_option("--scenario", scenario_file, "scenario YAML file, or a shipped scenario by name (forest-3)")
      ->required();
  app.add_option("--id", id, "this agent's id in the scenario")->required();
  app.add_option("--reference", reference_file,
                 "fly this B-spline (JSON, see agent/mission/reference_file.hpp) instead of planning; the "
                 "front end still plans and shares paths");
  app.add_option("--out", out_dir, "write this agent's maps here at the end (map3d-agent-K.bt, grid2d-agent-K.png)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
  std::string command = "auto";
  app.add_option("--command", command,
                 "what the agent commands: auto (the default: rotor speeds in lockstep, setpoints in realtime), "
                 "rotor-speeds (its controller closes every loop over DDS) or setpoints (position to jerk and yaw, "
                 "tracked by the controller next to the vehicle, as a PX4 offboard setpoint)")
      ->check(CLI::IsMember({"auto", "rotor-speeds", "setpoints"}));
  std::string fault;
  app.add_option("--inject-fault", fault,
                 "fault injection for tests: silent-trajectories@T stops sharing trajectories from sim time T "
                 "(poses, paths and the flight go on)");
  dds_flags.addTo(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  swarm::terminateWithLauncher();
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  try {
    swarm::log::init("swarm-agent-" + std::to_string(id), log_level);
    const swarm::Scenario sc = swarm::loadScenarioFile(swarm::resolveScenario(scenario_file));
    const swarm::AgentSpec* me = sc.findAgent(id);
    if (me == nullptr) {
      spdlog::error("{}: agents: no agent with id {}", scenario_file, id);
      return 2;
    }
    double silent_trajectories_from = std::numeric_limits<double>::infinity();
    if (!fault.empty()) {
      const std::string kind = "silent-trajectories@";
      char* end = nullptr;
      const double t = fault.rfind(kind, 0) == 0 ? std::strtod(fault.c_str() + kind.size(), &end) : NAN;
      if (!std::isfinite(t) || end == nullptr || end == fault.c_str() + kind.size() || *end != '\0') {
        spdlog::error("--inject-fault {}: expected silent-trajectories@T with T a sim time in seconds", fault);
        return 2;
      }
      silent_trajectories_from = t;
      spdlog::warn("fault injection: no swarm/trajectory from t = {} s", t);
    }
    std::optional<swarm::UniformBSpline> reference;
    if (!reference_file.empty()) reference = swarm::agent::loadReferenceFile(reference_file);
    const swarm::dds::DdsOptions dds = dds_flags.finish();
    swarm::agent::AgentLink link(dds, id, sc);
    swarm::agent::AgentCore core(sc, id, std::move(reference));
    using Mode = swarm::agent::AgentCore::CommandMode;
    core.commandMode(command == "setpoints"      ? Mode::kSetpoints
                     : command == "rotor-speeds" ? Mode::kRotorSpeeds
                                                 : Mode::kAuto);
    spdlog::info("agent {} up: start [{:.1f}, {:.1f}, {:.1f}] goal [{:.1f}, {:.1f}, {:.1f}], DDS domain {}", id,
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
    if (!out_dir.empty()) {
      try {
        core.saveMaps(out_dir);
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
  } catch (const std::invalid_argument& e) {  // a bad flag or file (DDS options, a reference file)
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {  // anything else failed: not the input's fault
    spdlog::error("{}", e.what());
    return 1;
  }
}
