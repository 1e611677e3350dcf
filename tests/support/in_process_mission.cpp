#include "tests/support/in_process_mission.hpp"

#include <memory>
#include <optional>
#include <stdexcept>
#include <type_traits>

#include "agent/node/own_samples.hpp"
#include "agent/node/tick_barrier.hpp"
#include "simulator/core/mission_files.hpp"
#include "simulator/core/world_core.hpp"
#include "simulator/core/world_samples.hpp"

namespace swarm::test {
namespace {

// One agent process, without its DDS link.
struct Agent {
  Agent(const Scenario& sc, std::uint32_t agent_id)
      : id(agent_id),
        barrier(agent_id, sc,
                [agent_id](const std::string& why) {
                  throw std::logic_error("agent " + std::to_string(agent_id) + " rejected a sample: " + why);
                }),
        core(sc, agent_id),
        samples(agent_id, sc.vehicle.rotor_speed_max) {
    process.fill(0);
    process[0] = static_cast<std::uint8_t>(id & 0xff);
    process[1] = static_cast<std::uint8_t>((id >> 8) & 0xff);
  }
  std::uint32_t id;
  agent::TickBarrier barrier;
  agent::AgentCore core;
  agent::OwnSamples samples;
  sim::ProcessId process{};
};

}  // namespace

InProcessResult flyInProcess(const Scenario& sc, const InProcessOptions& options) {
  std::optional<sim::MissionFiles> files;
  if (!options.out_dir.empty()) files.emplace(options.out_dir);
  sim::WorldCore world(sc, {true, options.timeout_s}, files ? &*files : nullptr);
  if (files) files->writeWorld(sc, world.recorder());
  sim::WorldSamples world_samples(true, 0.0);
  std::vector<std::unique_ptr<Agent>> agents;
  for (const AgentSpec& a : sc.agents) agents.push_back(std::make_unique<Agent>(sc, a.id));

  // A sample an agent shares reaches every other agent's barrier.
  const auto share = [&](const Agent& from, const auto& sample) {
    for (const auto& to : agents) {
      if (to.get() == &from) continue;
      using S = std::decay_t<decltype(sample)>;
      if constexpr (std::is_same_v<S, Pose>) to->barrier.pose(sample);
      if constexpr (std::is_same_v<S, Path>) to->barrier.path(sample);
      if constexpr (std::is_same_v<S, Priority>) to->barrier.priority(sample);
      if constexpr (std::is_same_v<S, Trajectory>) to->barrier.trajectory(sample);
    }
  };
  // The world writes a tick; every agent answers it.
  const auto tick = [&](MissionPhase phase) {
    const sim::TickSamples& out = world_samples.tick(world, phase);
    for (std::size_t i = 0; i < agents.size(); ++i) {
      agents[i]->barrier.clock(out.clock);
      agents[i]->barrier.groundTruth(out.ground_truth[i]);
    }
    for (const LidarScan* s : out.scans)
      agents[static_cast<std::size_t>(world.indexOf(s->agent_id()))]->barrier.scan(*s);
    for (const auto& a : agents) {
      agent::TickInput in;
      agent::TickBarrier::Lack lack;
      const agent::TickBarrier::Result r = a->barrier.next(in, lack);
      if (r == agent::TickBarrier::Result::kEnded) continue;
      if (r == agent::TickBarrier::Result::kWaiting) {
        throw std::logic_error("agent " + std::to_string(a->id) + " waits at tick " + std::to_string(out.clock.tick()) +
                               " for " + lack.why + ", though every sample was handed over");
      }
      const agent::TickOutput o = a->core.step(in);
      if (options.observe) options.observe(a->core, in, o);
      const auto send = [&](const auto& sample) {
        if constexpr (std::is_same_v<std::decay_t<decltype(sample)>, Status>) {
          world.status({sample, a->process});
        } else {
          share(*a, sample);
        }
        return true;
      };
      bool fault = false;
      world.command({a->samples.answer(
                         in, o, send, [] { return agent::OwnSamples::Counters{}; }, fault),
                     1, a->process, false});
    }
  };

  tick(PHASE_WAITING);
  if (!world.allJoined()) throw std::logic_error("an agent did not answer the waiting phase");
  InProcessResult result;
  while (true) {
    const sim::WorldCore::StepResult step = world.step();
    result.collisions += static_cast<int>(step.collisions.size());
    if (step.end) {
      result.end_reason = step.end->reason;
      break;
    }
    tick(PHASE_RUNNING);
    if (const sim::WorldCore::Missing m = world.missing(); !m.none()) {
      throw std::logic_error("tick " + std::to_string(world.tick()) + ": " + std::to_string(m.commands) +
                             " answers and " + std::to_string(m.statuses) + " statuses missing in process");
    }
  }
  sim::MissionRecorder::Context ctx;
  ctx.clock = "lockstep";
  ctx.sim_time_s = world.time();
  ctx.timed_out = result.end_reason == "timeout";
  ctx.end_reason = result.end_reason;
  result.report = world.report(ctx);
  if (files) sim::writeJson(options.out_dir + "/report.json", result.report);
  result.sim_time = world.time();
  result.success = world.success();
  result.all_reached = true;
  for (const nlohmann::json& a : result.report["agents"]) {
    result.all_reached = result.all_reached && a.value("reached_goal", false);
    result.path_length.push_back(a.value("path_length_m", 0.0));
  }
  if (result.report["min_separation_m"].is_number()) result.min_separation = result.report["min_separation_m"];
  return result;
}

}  // namespace swarm::test
