#include "tests/support/in_process_mission.hpp"

#include <cstdio>
#include <memory>

#include "simulator/sim/world_sim.hpp"

namespace swarm::test {
namespace {

// What peers know of an agent: its last published pose, path, trajectory and priority.
struct Shared {
  planning::PeerState peer;
  std::vector<planning::PriorityMessage> messages;  // published at the last tick
};

}  // namespace

InProcessResult flyInProcess(const Scenario& sc, double timeout_s, const TickObserver& observe) {
  sim::WorldSim world(sc);
  const std::size_t n = sc.agents.size();
  std::vector<std::unique_ptr<agent::AgentCore>> cores;
  std::vector<Shared> shared(n);
  for (std::size_t i = 0; i < n; ++i) {
    cores.push_back(std::make_unique<agent::AgentCore>(sc, sc.agents[i].id));
    shared[i].peer.id = sc.agents[i].id;
    shared[i].peer.priority = sc.agents[i].priority;
  }
  std::vector<LidarScanData> scans(n);
  std::vector<bool> scan_fresh(n, false);
  auto castScans = [&] {
    if (!world.scanDue()) return;
    for (std::size_t i = 0; i < n; ++i) {
      if (world.state(i).mode == VehicleMode::kCrashed) continue;
      world.scan(i, scans[i]);
      scan_fresh[i] = true;
    }
  };
  InProcessResult result;
  result.path_length.assign(n, 0.0);
  std::vector<Eigen::Vector3d> last(n);
  for (std::size_t i = 0; i < n; ++i) last[i] = world.state(i).position;
  castScans();
  std::vector<sim::VehicleCommand> commands(n);
  std::uint32_t priority_version = 0;
  for (bool running = false;; running = true) {
    // Every agent answers the tick, seeing its peers as they were published at the previous one.
    std::vector<Shared> next = shared;
    for (std::size_t i = 0; i < n; ++i) {
      agent::TickInput in;
      in.tick = world.tick();
      in.time = world.time();
      in.dt = world.dt();
      in.lockstep = true;
      in.running = running;
      const sim::VehicleState s = world.state(i);
      in.own = {world.time(),
                s.position,
                s.velocity,
                s.acceleration,
                s.orientation,
                s.angular_velocity,
                s.rotor_speed,
                running ? world.time() - world.dt() : -1.0,  // lockstep: the command of the previous tick
                s.mode};
      if (running && scan_fresh[i]) {
        in.scan = scans[i];
        scan_fresh[i] = false;
      }
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        in.peers.push_back(shared[j].peer);
        in.peers.back().live = world.inMission(j);
        for (const planning::PriorityMessage& m : shared[j].messages) in.priority_messages.push_back(m);
      }
      const agent::TickOutput out = cores[i]->step(in);
      if (observe) observe(*cores[i], in, out);
      commands[i].rotor_speed = out.rotor_speed;
      commands[i].armed = out.armed;
      planning::PeerState& p = next[i].peer;
      if (out.share_pose) {
        p.stamp = in.time;
        p.position = out.estimate.position;
        p.velocity = out.estimate.velocity;
        p.position_sigma = out.position_sigma;
        ++p.seq;
      }
      if (out.path) {
        p.path = *out.path;
        p.priority = out.path->priority;
      }
      if (out.trajectory) p.trajectory = *out.trajectory;
      next[i].messages.clear();
      for (planning::PriorityMessage m : out.messages) {
        m.from = sc.agents[i].id;
        m.version = ++priority_version;
        p.priority = m.level;
        next[i].messages.push_back(m);
      }
    }
    shared = std::move(next);
    bool all = true;
    for (std::size_t i = 0; i < n; ++i) {
      all = all && (cores[i]->state() == agent::MissionState::kGoalReached ||
                    cores[i]->state() == agent::MissionState::kLanded);
    }
    result.all_reached = all;
    if (all || result.collisions > 0 || world.time() >= timeout_s) break;
    for (std::size_t i = 0; i < n; ++i) world.command(i, commands[i]);
    result.collisions += static_cast<int>(world.advance().size());
    char line[160];
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = world.state(i).position;
      result.path_length[i] += (p - last[i]).norm();
      last[i] = p;
      std::snprintf(line, sizeof line, "%.17g,%u,%.17g,%.17g,%.17g\n", world.time(), sc.agents[i].id, p.x(), p.y(),
                    p.z());
      result.ground_truth += line;
      for (std::size_t j = i + 1; j < n; ++j) {
        result.min_separation = std::min(result.min_separation, (p - world.state(j).position).norm());
      }
    }
    castScans();
  }
  result.sim_time = world.time();
  return result;
}

}  // namespace swarm::test
