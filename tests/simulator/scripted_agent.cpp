// Test fixture standing in for swarm-agent: it flies a scripted reference (vertical take-off to the start
// altitude, then a minimum-jerk straight line to the goal, then hold) with the cascaded controller, over
// the real DDS boundary (agent/node). Modes for the world's tests:
//   --bad-commands        before each good command, send bad ones (negative, huge, unknown id, future tick)
//                         from a second writer of its own process
//   --nan-after S         its own commands carry a NaN rotor speed after S seconds of sim time (a fault)
//   --impostor            another process sends well-formed full-throttle commands under this agent's id, and
//                         NaN ones
//   --silent-after S      stop answering after S seconds of sim time (the process stays up)
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <limits>

#include "common/control/controller.hpp"
#include "agent/control/min_jerk.hpp"
#include "agent/node/agent_link.hpp"
#include "common/dds/writer.hpp"
#include "common/log/log.hpp"
#include "common/scenario/scenario.hpp"

int main(int argc, char** argv) {
  CLI::App app("scripted agent (test fixture)");
  std::string scenario_file;
  std::uint32_t id = 0;
  bool bad_commands = false, impostor = false;
  double silent_after = std::numeric_limits<double>::infinity();
  double nan_after = std::numeric_limits<double>::infinity();
  double speed = 1.0;
  swarm::dds::DdsFlags dds_flags;
  app.add_option("--scenario", scenario_file)->required();
  app.add_option("--id", id)->required();
  app.add_flag("--bad-commands", bad_commands);
  app.add_flag("--impostor", impostor);
  app.add_option("--silent-after", silent_after);
  app.add_option("--nan-after", nan_after);
  app.add_option("--speed", speed, "cruise speed of the straight line [m/s]");
  dds_flags.addTo(app);
  CLI11_PARSE(app, argc, argv);
  swarm::log::init("scripted-agent-" + std::to_string(id), "warn");
  const swarm::Scenario sc = swarm::loadScenarioFile(scenario_file);
  const swarm::AgentSpec* me = sc.findAgent(id);
  if (me == nullptr) {
    spdlog::error("no agent {} in {}", id, scenario_file);
    return 2;
  }
  const swarm::dds::DdsOptions dds = dds_flags.finish();
  swarm::agent::AgentLink link(dds, id, sc);
  swarm::control::CascadedController controller(swarm::control::ControllerParams(), sc.vehicle);
  // Bad commands come from a second writer of this process (they pass as this agent's and must fail the
  // world's checks); an impostor is another process that sends well-formed commands under this agent's id.
  std::unique_ptr<swarm::dds::Writer<swarm::ControlCommand>> rogue_writer;
  if (bad_commands) rogue_writer = std::make_unique<swarm::dds::Writer<swarm::ControlCommand>>(link.participant(), id);
  std::unique_ptr<swarm::dds::Participant> impostor_participant;
  std::unique_ptr<swarm::dds::Writer<swarm::ControlCommand>> impostor_writer;
  if (impostor) {
    impostor_participant = std::make_unique<swarm::dds::Participant>(dds, "impostor");
    impostor_writer = std::make_unique<swarm::dds::Writer<swarm::ControlCommand>>(*impostor_participant, id);
  }
  std::uint64_t rogue_seq = 1u << 30;

  const Eigen::Vector3d ground(me->start.x(), me->start.y(), sc.bounds.min.z() + sc.vehicle.radius);
  const double climb_time = 2.0 + (me->start.z() - ground.z());
  const double cruise_time = 1.875 * (me->goal - me->start).norm() / speed + 1.0;  // min-jerk peak = 1.875 x mean
  double start_time = -1.0;
  bool reached = false;
  swarm::agent::TickInput in;
  while (true) {
    const auto status = link.waitTick(std::chrono::seconds(30), in);
    if (status == swarm::agent::TickStatus::kEnded) break;
    if (status == swarm::agent::TickStatus::kTimeout) {
      spdlog::error("no tick for 30 s; giving up");
      return 1;
    }
    if (in.time > silent_after) continue;
    std::array<double, 4> rotors{};
    bool armed = false;
    if (in.running) {
      if (start_time < 0) start_time = in.time;
      const double t = in.time - start_time;
      swarm::control::Reference ref =
          t < climb_time ? swarm::control::minimumJerk(ground, me->start, climb_time, t)
                         : swarm::control::minimumJerk(me->start, me->goal, cruise_time, t - climb_time);
      const swarm::control::ControlState cs{in.own.position, in.own.velocity, in.own.orientation,
                                            in.own.angular_velocity};
      rotors = controller.update(cs, ref, in.dt).rotor_speed;
      armed = true;
      reached = reached || (in.own.position - me->goal).norm() < 0.5 * sc.mission.goal_tolerance_m;
    }
    if (rogue_writer) {
      auto bad = [&](double w, std::uint32_t agent, std::uint64_t tick) {
        swarm::ControlCommand c;
        c.agent_id(agent);
        c.header().stamp(in.time);
        c.header().seq(++rogue_seq);
        c.tick(tick);
        c.rotor_speed({w, 500.0, 500.0, 500.0});
        c.armed(true);
        rogue_writer->write(c);
      };
      bad(-100.0, id, in.tick);
      bad(1e9, id, in.tick);
      bad(500.0, 999, in.tick);     // unknown agent id
      bad(500.0, id, in.tick + 5);  // answers a future tick
    }
    if (impostor_writer && in.running && in.tick > 10) {  // after this agent's own commands went out
      swarm::ControlCommand c;
      c.agent_id(id);
      c.header().stamp(in.time);
      c.header().seq(++rogue_seq);
      c.tick(in.tick);
      const double w = sc.vehicle.rotor_speed_max;  // valid, and full throttle: it would change the flight
      c.rotor_speed({w, w, w, w});
      c.armed(true);
      impostor_writer->write(c);
      // A NaN from the agent itself is a fault that fails its vehicle; from another process it is dropped.
      c.header().seq(++rogue_seq);
      c.rotor_speed({std::numeric_limits<double>::quiet_NaN(), w, w, w});
      impostor_writer->write(c);
    }
    // Status first: the command announces the status version it follows (the lockstep barrier).
    if (in.tick % 50 == 0 || !in.running) {
      swarm::agent::StatusReport r;
      r.state = reached ? 3 : (in.running ? 2 : 0);  // AGENT_GOAL_REACHED, AGENT_FLYING, AGENT_STARTING
      r.goal_reached = reached;
      r.distance_to_goal = (in.own.position - me->goal).norm();
      link.publishStatus(in.time, r);
    }
    if (in.time > nan_after) rotors[0] = std::numeric_limits<double>::quiet_NaN();
    link.sendCommand(in, rotors, armed);
  }
  return 0;
}
