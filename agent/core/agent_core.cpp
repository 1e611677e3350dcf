#include "agent/core/agent_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "common/core/random.hpp"
#include "common/scenario/reference_file.hpp"

namespace swarm::agent {
namespace {

// Random streams of one agent (Rng::forStream's `stream`), offset by the agent id.
constexpr std::uint64_t kNoiseStream = 0x4E0'0000'0000ULL;    // localisation noise, one sub-stream per tick
constexpr std::uint64_t kPlannerStream = 0x9F0'0000'0000ULL;  // the front end's sampler
constexpr double kStatusPeriod = 1.0;                         // swarm/status at least this often [s]
constexpr int kFlownMarkEvery = 5;                            // scans between two marks of the flown path
constexpr double kPoseExtrapolation = 0.2;                    // a peer's pose is carried on at most this long [s]

double yawOf(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

const AgentSpec& agentOf(const Scenario& sc, std::uint32_t id) {
  const AgentSpec* me = sc.findAgent(id);
  if (me == nullptr) throw std::invalid_argument("agents: no agent with id " + std::to_string(id));
  return *me;
}

// In lockstep a run must not depend on how fast or loaded this machine is: the planners' wall-clock budgets
// are lifted, and their iteration caps (rrt.max_iterations, optimizer.max_iterations) bound the work instead.
config::PlannerParams planningParams(config::PlannerParams p, bool lockstep) {
  if (lockstep) {
    p.frontend_budget_ms = 1e4;
    p.optimizer.max_time_ms = 1e4;
  }
  return p;
}

MissionConfig missionConfig(const Scenario& sc, const AgentSpec& me) {
  MissionConfig mc;
  mc.start = me.start;
  mc.goal = me.goal;
  mc.ground_z = sc.bounds.min.z() + sc.vehicle.radius;
  mc.goal_tolerance = sc.mission.goal_tolerance_m;
  mc.v_max = sc.planner.v_max;
  mc.a_max = sc.planner.a_max;
  mc.emergency_distance = sc.planner.emergency_distance;
  mc.land_at_goal = sc.mission.land_at_goal;
  mc.late_failsafe_handling = sc.planner.late_failsafe_handling;
  return mc;
}

}  // namespace

AgentCore::AgentCore(const Scenario& scenario, std::uint32_t id, std::optional<UniformBSpline> reference)
    : scenario_(scenario),
      id_(id),
      me_(agentOf(scenario_, id)),
      reference_(std::move(reference)),
      perception_(scenario_.planner.mapping, scenario_.planner.grid_cell, scenario_.bounds.min, scenario_.bounds.max,
                  scenario_.vehicle.radius),
      mission_config_(missionConfig(scenario_, me_)),
      fsm_(mission_config_),
      controller_(scenario_.planner.controller, scenario_.vehicle),
      predictor_(scenario_.vehicle) {}

std::optional<AgentCore::CommandMode> AgentCore::commandModeNamed(const std::string& name) {
  if (name.empty() || name == "auto") return CommandMode::kAuto;
  if (name == "rotor-speeds") return CommandMode::kRotorSpeeds;
  if (name == "setpoints") return CommandMode::kSetpoints;
  return std::nullopt;
}

// One tick: the own state estimate, then (while the mission runs) the scan into the map and the planner's
// step, then the state machine and the command, then the status when it is due.
TickOutput AgentCore::step(const TickInput& input) {
  TickInput unhandled;
  if (!scenario_.planner.peer_down_handling) {  // test-only: see PlannerParams
    unhandled = input;
    for (PeerState& p : unhandled.peers) p.live = true;
  }
  const TickInput& in = scenario_.planner.peer_down_handling ? input : unhandled;
  TickOutput out;
  const double t0 = threadCpuMs();
  const OwnState est = estimate(in);
  out.estimate = est;
  // Shared at pose_rate_hz on the tick count (so that runs replay), at every waiting tick (peers learn where
  // this vehicle stands before the mission starts).
  const auto pose_every = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::lround(1.0 / (in.dt * scenario_.planner.pose_rate_hz))));
  out.share_pose = !in.running || in.tick % pose_every == 0;
  out.position_sigma = scenario_.planner.localization_noise;

  MissionInputs mi = missionInputs(in, est);
  double scan_ms = 0.0, plan_ms = 0.0;
  planning::PlanningOutput plan;
  // While the world waits for every agent to join, an agent may answer tick 0 any number of times: nothing
  // but the state machine (which waits for the world) runs then, so that the count changes nothing.
  if (in.running) {
    scan_ms = perceive(in, est, mi);
    const double p0 = threadCpuMs();
    plan = planStep(in, est);
    plan_ms = threadCpuMs() - p0;
  }
  const MissionOutput mo = command(in, est, mi, out);
  if (in.running) control_ms_.add(threadCpuMs() - t0 - scan_ms - plan_ms);

  out.path = std::move(plan.path);
  out.messages = std::move(plan.messages);
  out.trajectory = std::move(plan.trajectory);
  out.status = statusDue(in, est, mo);
  return out;
}

// Ground truth with optional Gaussian position noise (the paper's localisation), drawn per tick.
OwnState AgentCore::estimate(const TickInput& in) const {
  OwnState est = in.own;
  const double sigma = scenario_.planner.localization_noise;
  if (sigma > 0) {
    Rng noise = Rng::forStream(scenario_.seed, kNoiseStream + id_, in.tick);
    est.position += Eigen::Vector3d(noise.normal(0, sigma), noise.normal(0, sigma), noise.normal(0, sigma));
  }
  return est;
}

MissionInputs AgentCore::missionInputs(const TickInput& in, const OwnState& est) const {
  MissionInputs mi;
  mi.time = in.time;
  mi.world_running = in.running;
  mi.position = est.position;
  mi.velocity = est.velocity;
  mi.yaw = yawOf(est.orientation);
  mi.state_age = in.time - in.own.stamp;
  mi.vehicle_out = in.own.condition == VehicleMode::kCrashed || in.own.condition == VehicleMode::kLost ||
                   in.own.condition == VehicleMode::kFailsafe;
  mi.vehicle_crashed = in.own.condition == VehicleMode::kCrashed;
  mi.previous_process = in.continue_after.path_version > 0;  // 0 only on a first start (AgentLink)
  mi.on_ground = est.position.z() < mission_config_.ground_z + 0.05;
  return mi;
}

// The live peers where they are now, the nearest one's distance for the state machine, and the tick's scan
// into the map (the peers carved out of it). Returns the mapping's CPU time [ms].
double AgentCore::perceive(const TickInput& in, const OwnState& est, MissionInputs& mi) {
  double nearest = 1e9;
  std::vector<Eigen::Vector3d> live_peers;
  for (const PeerState& p : in.peers) {
    if (p.live && p.stamp >= 0) {
      // Where it is now: its last pose (up to 1 / pose_rate_hz old) carried on at its velocity.
      const double age = std::clamp(in.time - p.stamp, 0.0, kPoseExtrapolation);
      const Eigen::Vector3d now = p.position + p.velocity * age;
      nearest = std::min(nearest, (now - est.position).norm());
      live_peers.push_back(now);
    }
  }
  mi.nearest_peer = nearest;
  if (!in.scan) return 0.0;
  const double m0 = threadCpuMs();
  perception_.integrate(*in.scan, live_peers);
  const double scan_ms = threadCpuMs() - m0;
  mapping_ms_.add(scan_ms);
  if (perception_.scans() % kFlownMarkEvery == 0) flown_.push_back({est.position.head<2>(), 0x2060ff});
  return scan_ms;
}

// The planner, made at the first running tick.
void AgentCore::makePlanner(const TickInput& in) {
  // Agents replan at evenly spread phases of the replan period, in scenario order.
  std::size_t index = 0;
  while (scenario_.agents[index].id != id_) ++index;
  const double phase =
      static_cast<double>(index) / static_cast<double>(scenario_.agents.size()) / scenario_.planner.replan_rate_hz;
  planner_ = std::make_unique<planning::AgentPlanner>(planningParams(scenario_.planner, in.lockstep),
                                                      planning::AgentGoal{id_, me_.priority, me_.goal, phase},
                                                      Rng::seedOf(scenario_.seed, kPlannerStream + id_),
                                                      planning::PeerFailsafe{scenario_.world.failsafe_timeout_s});
  if (me_.guidance) {
    front_end::Path2D frozen = {me_.start.head<2>()};
    frozen.insert(frozen.end(), me_.guidance->begin(), me_.guidance->end());
    frozen.push_back(me_.goal.head<2>());
    planner_->freezeGuidance(std::move(frozen));
  }
  planner_->continueVersionsAfter(in.continue_after.path_version, in.continue_after.trajectory_version);
  planner_->keepInternals(keep_internals_);
}

// The planner's step (the front end also runs in reference mode: it plans and shares paths), and the
// trajectory the state machine hands the controller from here on.
planning::PlanningOutput AgentCore::planStep(const TickInput& in, const OwnState& est) {
  if (!planner_) makePlanner(in);
  planning::PlanningInput pin;
  pin.time = in.time;
  pin.position = est.position;
  pin.velocity = est.velocity;
  pin.active = fsm_.state() == MissionState::kFlying || fsm_.state() == MissionState::kEmergency;
  pin.following = fsm_.state() == MissionState::kFlying;
  pin.map_updated = in.scan.has_value();
  pin.plan_trajectory = !reference_;
  pin.map = &perception_.clearance();
  pin.peers = &in.peers;
  pin.messages = &in.priority_messages;
  planning::PlanningOutput plan = planner_->step(pin);
  if (!plan.log.empty()) spdlog::info("t={:.2f} s: {}", in.time, plan.log);
  if (plan.frontend_ms >= 0) frontend_ms_.add(plan.frontend_ms);
  if (plan.backend_ms >= 0) backend_ms_.add(plan.backend_ms);
  if (reference_) {
    if (fsm_.flyingSince() >= 0 && !trajectory_) trajectory_ = shifted(*reference_, fsm_.flyingSince());
  } else if (planner_->trajectory() != nullptr) {
    trajectory_ = *planner_->trajectory();
    if (plan.trajectory) trajectory_safe_ = plan.safe;
  }
  return plan;
}

// The state machine's step and the command it asks for: a setpoint, or rotor speeds from the controller.
MissionOutput AgentCore::command(const TickInput& in, const OwnState& est, MissionInputs& mi, TickOutput& out) {
  mi.trajectory = trajectory_ ? &*trajectory_ : nullptr;
  const bool setpoints =
      command_mode_ == CommandMode::kSetpoints || (command_mode_ == CommandMode::kAuto && !in.lockstep);
  if (setpoints != setpoints_) {
    // A switch (the clock's mode changed, e.g. a world resumed in the other one): the agent's controller
    // starts again from where the vehicle is, not from integrators it stopped updating.
    spdlog::info("t={:.2f} s: commanding {}", in.time, setpoints ? "setpoints" : "rotor speeds");
    controller_.reset();
    setpoints_ = setpoints;
  }
  // Realtime over a network: the command of this tick takes effect `lead` ticks late (0 in lockstep).
  // With setpoints the vehicle's own controller closes the loop and extrapolates the setpoint to its now.
  const int lead = in.lockstep || mi.on_ground || setpoints_ || !scenario_.planner.latency_prediction
                       ? 0
                       : control::LatencyPredictor::steps(in.own.stamp, in.own.command_stamp, in.dt);
  mi.reference_lead = lead * in.dt;
  mi.trajectory_safe = trajectory_safe_;
  const MissionOutput mo = fsm_.step(mi);
  if (mo.changed) {
    spdlog::info("t={:.2f} s: {} ({})", in.time, stateName(mo.state), mo.detail);
    if (mo.state == MissionState::kTakingOff) controller_.reset();
  }
  if (mo.fly && setpoints_) {
    out.setpoint = mo.reference;
  } else if (mo.fly) {
    control::ControlState state{est.position, est.velocity, est.orientation, est.angular_velocity};
    // Realtime over a network: close the loop on the state the vehicle will be in when this command arrives.
    // In lockstep the loop has no delay beyond its one tick, and the state is used as it is.
    if (lead > 0) state = predictor_.predict(state, in.own.rotor_speed, in.own.stamp, in.own.command_stamp, in.dt);
    out.rotor_speed = controller_.update(state, mo.reference, in.dt).rotor_speed;
  }
  out.armed = mo.armed;
  predictor_.sent(in.time, mo.armed ? out.rotor_speed : std::array<double, 4>{});
  return mo;
}

// The status, when the state or the planner's detail changed, every kStatusPeriod, and at every waiting tick.
std::optional<StatusReport> AgentCore::statusDue(const TickInput& in, const OwnState& est, const MissionOutput& mo) {
  const std::string& planner_detail = planner_ ? planner_->detail() : last_planner_detail_;
  const bool detail_changed = planner_detail != last_planner_detail_;
  last_planner_detail_ = planner_detail;
  std::vector<std::uint32_t> down, off;
  if (planner_) {
    down = planner_->peersDown();
    off = planner_->peersOffTrajectory();
  }
  const bool peers_changed = down != last_peers_down_ || off != last_peers_off_;
  if (!(mo.changed || detail_changed || peers_changed || in.time - last_status_ >= kStatusPeriod || !in.running)) {
    return std::nullopt;
  }
  last_peers_down_ = down;
  last_peers_off_ = off;
  StatusReport status;
  status.state = static_cast<int>(mo.state);
  status.goal_reached = mo.state == MissionState::kGoalReached || mo.state == MissionState::kLanding ||
                        mo.state == MissionState::kLanded;
  status.distance_to_goal = (est.position - me_.goal).norm();
  status.detail = planner_detail.empty() || mo.state != MissionState::kFlying ? mo.detail : planner_detail;
  status.replans = planner_ ? planner_->replans() : 0;
  status.control = control_ms_;
  status.mapping = mapping_ms_;
  status.frontend = frontend_ms_;
  status.backend = backend_ms_;
  status.peers_down = std::move(down);
  status.peers_off_trajectory = std::move(off);
  last_status_ = in.time;
  return status;
}

void AgentCore::saveMaps(const std::string& dir) {
  std::vector<mapping::GlobalGrid2D::Mark> marks = flown_;
  marks.push_back({me_.start.head<2>(), 0x00c000});
  marks.push_back({me_.goal.head<2>(), 0xff0000});
  std::filesystem::create_directories(dir);
  perception_.save(dir + "/map3d-agent-" + std::to_string(id_) + ".bt",
                   dir + "/grid2d-agent-" + std::to_string(id_) + ".png", marks);
}

std::vector<std::string> AgentCore::summary() const {
  std::vector<std::string> lines;
  std::ostringstream m;
  m.precision(3);
  m << "mapping: " << mapping_ms_.count() << " scans, median " << mapping_ms_.quantileMs(0.5) << " ms, p99 "
    << mapping_ms_.quantileMs(0.99) << " ms of CPU; maps " << static_cast<double>(perception_.memoryBytes()) / 1e6
    << " MB, OctoMap " << perception_.persistent().occupiedLeaves() << " occupied leaves, 2-D grid "
    << perception_.grid().count(mapping::Cell::kOccupied) << " occupied / "
    << perception_.grid().count(mapping::Cell::kFree) << " free / " << perception_.grid().count(mapping::Cell::kUnknown)
    << " unknown cells; distance field computed for " << perception_.field().computed() << " of them (on demand), mean "
    << (perception_.field().computed() > 0
            ? perception_.field().computeMs() / static_cast<double>(perception_.field().computed())
            : 0.0)
    << " ms";
  lines.push_back(m.str());
  std::ostringstream p;
  p.precision(3);
  p << "planning: front end " << frontend_ms_.count() << " runs, median " << frontend_ms_.quantileMs(0.5) << " ms, p99 "
    << frontend_ms_.quantileMs(0.99) << " ms; back end " << backend_ms_.count() << " runs, median "
    << backend_ms_.quantileMs(0.5) << " ms, p99 " << backend_ms_.quantileMs(0.99) << " ms of CPU; "
    << (planner_ ? planner_->path().version : 0) << " paths";
  lines.push_back(p.str());
  std::ostringstream c;
  c.precision(3);
  c << "control: " << control_ms_.count() << " ticks, median " << control_ms_.quantileMs(0.5) << " ms, p99 "
    << control_ms_.quantileMs(0.99) << " ms, max " << control_ms_.maxMs() << " ms of CPU";
  lines.push_back(c.str());
  return lines;
}

}  // namespace swarm::agent
