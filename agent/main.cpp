// swarm-agent: one quadrotor. Its loop runs on the world's sim time: every tick it takes the own state
// (and scan, and what peers shared) from the DDS boundary, maps, plans (front end and back end, at their
// rates), steps the mission state machine, runs the controller and answers with a command. See
// agent/node/agent_link.hpp (DDS), agent/mapping/, agent/planning/agent_planner.hpp, agent/mission/,
// agent/control/.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <sys/resource.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <memory>
#include <optional>

#include "agent/control/controller.hpp"
#include "agent/mapping/perception.hpp"
#include "agent/mission/mission_fsm.hpp"
#include "agent/mission/reference_file.hpp"
#include "agent/node/agent_link.hpp"
#include "agent/planning/agent_planner.hpp"
#include "common/core/process.hpp"
#include "common/core/random.hpp"
#include "common/core/timing_stats.hpp"
#include "common/log/log.hpp"
#include "common/scenario/scenario.hpp"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

double yawOf(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

// In lockstep a run must not depend on how fast or loaded this machine is: the planners' wall-clock budgets
// are lifted, and their iteration caps (rrt.max_iterations, optimizer.max_iterations) bound the work instead.
swarm::config::PlannerParams planningParams(swarm::config::PlannerParams p, bool lockstep) {
  if (lockstep) {
    p.frontend_budget_ms = 1e4;
    p.optimizer.max_time_ms = 1e4;
  }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("swarm-agent: one quadrotor of a skyswarm mission (mapping, planning, control)");
  std::string scenario_file, reference_file, out_dir, log_level = "info";
  std::uint32_t id = 0;
  swarm::dds::DdsFlags dds_flags;
  app.add_option("--scenario", scenario_file, "scenario YAML file")->required();
  app.add_option("--id", id, "this agent's id in the scenario")->required();
  app.add_option("--reference", reference_file,
                 "fly this B-spline (JSON, see agent/mission/reference_file.hpp) instead of planning; the "
                 "front end still plans and shares paths");
  app.add_option("--out", out_dir, "write this agent's maps here at the end (map3d-agent-K.bt, grid2d-agent-K.png)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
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
    const swarm::Scenario sc = swarm::loadScenarioFile(scenario_file);
    const swarm::AgentSpec* me = sc.findAgent(id);
    if (me == nullptr) {
      spdlog::error("{}: agents: no agent with id {}", scenario_file, id);
      return 2;
    }
    std::optional<swarm::UniformBSpline> reference;
    if (!reference_file.empty()) reference = swarm::agent::loadReferenceFile(reference_file);
    const swarm::dds::DdsOptions dds = dds_flags.finish();
    swarm::agent::AgentLink link(dds, id, sc.vehicle.rotor_speed_max, swarm::agent::AgentLink::membersOf(sc));
    swarm::mapping::Perception perception(sc.planner.mapping, sc.planner.grid_cell, sc.bounds.min, sc.bounds.max,
                                          sc.vehicle.radius);
    std::vector<Eigen::Vector3d> live_peers;
    std::vector<swarm::mapping::GlobalGrid2D::Mark> flown;  // for the grid's picture
    swarm::TimingStats mapping_ms, frontend_ms, backend_ms;
    std::string last_planner_detail;

    swarm::agent::MissionConfig mc;
    mc.start = me->start;
    mc.goal = me->goal;
    mc.ground_z = sc.bounds.min.z() + sc.vehicle.radius;
    mc.goal_tolerance = sc.mission.goal_tolerance_m;
    mc.v_max = sc.planner.v_max;
    mc.a_max = sc.planner.a_max;
    mc.emergency_distance = sc.planner.emergency_distance;
    mc.land_at_goal = sc.mission.land_at_goal;
    swarm::agent::MissionFsm fsm(mc);
    swarm::control::CascadedController controller(sc.planner.controller, sc.vehicle);
    swarm::Rng noise = swarm::Rng::forStream(sc.seed, id);
    // Made at the first tick, when the clock mode is known. Predicted separations below the emergency
    // distance are refused by the back end as well.
    std::unique_ptr<swarm::planning::AgentPlanner> planner;
    std::optional<swarm::UniformBSpline> trajectory;
    bool trajectory_safe = true;
    swarm::agent::StatusReport status;
    swarm::TimingStats control_ms;
    double last_status = -1e9;
    spdlog::info("agent {} up: start [{:.1f}, {:.1f}, {:.1f}] goal [{:.1f}, {:.1f}, {:.1f}], DDS domain {}", id,
                 me->start.x(), me->start.y(), me->start.z(), me->goal.x(), me->goal.y(), me->goal.z(), dds.domain);

    swarm::agent::TickInput in;
    while (!g_stop) {
      const auto got = link.waitTick(std::chrono::seconds(30), in);
      if (got == swarm::agent::TickStatus::kEnded) {
        spdlog::info("the world ended the mission; exiting");
        break;
      }
      if (got == swarm::agent::TickStatus::kTimeout) {
        if (g_stop) break;
        spdlog::error("no clock from the world for 30 s; giving up");
        return 1;
      }
      const double t0 = swarm::threadCpuMs();
      // Own state estimate: ground truth with optional Gaussian position noise (the paper's localisation).
      swarm::agent::OwnState est = in.own;
      const double sigma = sc.planner.localization_noise;
      if (sigma > 0) est.position += Eigen::Vector3d(noise.normal(0, sigma), noise.normal(0, sigma), noise.normal(0, sigma));

      double nearest = 1e9;
      live_peers.clear();
      for (const swarm::agent::PeerState& p : in.peers) {
        if (p.live && p.stamp >= 0) {
          nearest = std::min(nearest, (p.position - est.position).norm());
          live_peers.push_back(p.position);
        }
      }
      double scan_ms = 0.0;
      if (in.scan) {
        const double m0 = swarm::threadCpuMs();
        perception.integrate(*in.scan, live_peers);
        scan_ms = swarm::threadCpuMs() - m0;
        mapping_ms.add(scan_ms);
        if (perception.scans() % 5 == 0) flown.push_back({est.position.head<2>(), 0x2060ff});
      }
      // Planning (the front end also runs in reference mode: it plans and shares paths).
      if (!planner) {
        planner = std::make_unique<swarm::planning::AgentPlanner>(
            planningParams(sc.planner, in.lockstep), swarm::planning::AgentGoal{id, me->priority, me->goal},
            sc.planner.emergency_distance, sc.seed ^ (0x9e3779b97f4a7c15ULL * (id + 1)));
      }
      const double p0 = swarm::threadCpuMs();
      swarm::planning::PlanningInput pin;
      pin.time = in.time;
      pin.position = est.position;
      pin.velocity = est.velocity;
      pin.active = fsm.state() == swarm::agent::MissionState::kFlying ||
                   fsm.state() == swarm::agent::MissionState::kEmergency;
      pin.following = fsm.state() == swarm::agent::MissionState::kFlying;
      pin.map_updated = in.scan.has_value();
      pin.plan_trajectory = !reference;
      pin.map = &perception.clearance();
      pin.peers = &in.peers;
      pin.messages = &in.priority_messages;
      swarm::planning::PlanningOutput plan = planner->step(pin);
      if (!plan.log.empty()) spdlog::info("t={:.2f} s: {}", in.time, plan.log);
      if (plan.frontend_ms >= 0) frontend_ms.add(plan.frontend_ms);
      if (plan.backend_ms >= 0) backend_ms.add(plan.backend_ms);
      const double plan_ms = swarm::threadCpuMs() - p0;
      if (reference) {
        if (fsm.flyingSince() >= 0 && !trajectory) trajectory = swarm::agent::shifted(*reference, fsm.flyingSince());
      } else if (planner->trajectory() != nullptr) {
        trajectory = *planner->trajectory();
        if (plan.trajectory) trajectory_safe = plan.safe;
      }

      swarm::agent::MissionInputs mi;
      mi.time = in.time;
      mi.world_running = in.running;
      mi.position = est.position;
      mi.velocity = est.velocity;
      mi.yaw = yawOf(est.orientation);
      mi.state_age = in.time - in.own.stamp;
      mi.vehicle_out = in.own.condition == swarm::agent::VehicleCondition::kCrashed ||
                       in.own.condition == swarm::agent::VehicleCondition::kLost ||
                       in.own.condition == swarm::agent::VehicleCondition::kFailsafe;
      mi.on_ground = est.position.z() < mc.ground_z + 0.05;
      mi.trajectory = trajectory ? &*trajectory : nullptr;
      mi.trajectory_safe = trajectory_safe;
      mi.nearest_peer = nearest;
      const swarm::agent::MissionOutput out = fsm.step(mi);
      if (out.changed) {
        spdlog::info("t={:.2f} s: {} ({})", in.time, swarm::agent::stateName(out.state), out.detail);
        if (out.state == swarm::agent::MissionState::kTakingOff) controller.reset();
      }

      std::array<double, 4> rotors{};
      if (out.fly) {
        rotors = controller
                     .update({est.position, est.velocity, est.orientation, est.angular_velocity}, out.reference, in.dt)
                     .rotor_speed;
      }
      control_ms.add(swarm::threadCpuMs() - t0 - scan_ms - plan_ms);

      // Everything shared first: the command announces its versions (the lockstep barrier).
      link.publishPose(in.time, est, sigma);
      if (plan.path) link.publishPath(in.time, *plan.path);
      for (const swarm::planning::PriorityMessage& m : plan.messages) link.publishPriority(in.time, m);
      if (plan.trajectory) link.publishTrajectory(in.time, *plan.trajectory);
      const bool detail_changed = planner->detail() != last_planner_detail;
      last_planner_detail = planner->detail();
      if (out.changed || detail_changed || in.time - last_status >= 1.0 || !in.running) {
        status.state = static_cast<int>(out.state);
        status.goal_reached = out.state == swarm::agent::MissionState::kGoalReached ||
                              out.state == swarm::agent::MissionState::kLanding ||
                              out.state == swarm::agent::MissionState::kLanded;
        status.distance_to_goal = (est.position - me->goal).norm();
        status.detail = planner->detail().empty() || out.state != swarm::agent::MissionState::kFlying
                            ? out.detail
                            : planner->detail();
        status.replans = planner->replans();
        status.control = control_ms;
        status.mapping = mapping_ms;
        status.frontend = frontend_ms;
        status.backend = backend_ms;
        link.publishStatus(in.time, status);
        last_status = in.time;
      }
      link.sendCommand(in, rotors, out.armed);
    }
    if (!out_dir.empty()) {
      flown.push_back({me->start.head<2>(), 0x00c000});
      flown.push_back({me->goal.head<2>(), 0xff0000});
      try {
        std::filesystem::create_directories(out_dir);
        perception.save(out_dir + "/map3d-agent-" + std::to_string(id) + ".bt",
                        out_dir + "/grid2d-agent-" + std::to_string(id) + ".png", flown);
      } catch (const std::exception& e) {
        spdlog::error("could not write the maps: {}", e.what());
      }
    }
    spdlog::info("mapping: {} scans, median {:.2f} ms, p99 {:.2f} ms of CPU; maps {:.1f} MB, OctoMap {} occupied "
                 "leaves, 2-D grid {} occupied / {} free / {} unknown cells",
                 mapping_ms.count(), mapping_ms.quantileMs(0.5), mapping_ms.quantileMs(0.99),
                 static_cast<double>(perception.memoryBytes()) / 1e6, perception.persistent().occupiedLeaves(),
                 perception.grid().count(swarm::mapping::Cell::kOccupied),
                 perception.grid().count(swarm::mapping::Cell::kFree),
                 perception.grid().count(swarm::mapping::Cell::kUnknown));
    spdlog::info("planning: front end {} runs, median {:.2f} ms, p99 {:.2f} ms; back end {} runs, median {:.2f} ms, "
                 "p99 {:.2f} ms of CPU; {} paths",
                 frontend_ms.count(), frontend_ms.quantileMs(0.5), frontend_ms.quantileMs(0.99), backend_ms.count(),
                 backend_ms.quantileMs(0.5), backend_ms.quantileMs(0.99), planner ? planner->path().version : 0);
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const double cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    spdlog::info("control: {} ticks, median {:.3f} ms, p99 {:.3f} ms, max {:.3f} ms of CPU; whole process "
                 "{:.3f} ms of CPU per tick (DDS threads included); {} samples rejected",
                 control_ms.count(), control_ms.quantileMs(0.5), control_ms.quantileMs(0.99), control_ms.maxMs(),
                 control_ms.count() ? 1e3 * cpu_s / static_cast<double>(control_ms.count()) : 0.0,
                 link.rejectedSamples());
    return 0;
  } catch (const swarm::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}
