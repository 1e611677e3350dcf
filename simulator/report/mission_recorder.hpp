#pragma once
// The mission report (docs/scenario-and-report.md), computed from ground truth only (never from what agents say about
// themselves), plus the planning statistics the agents publish in swarm/status.
//   collisions           contact episodes that count (simulator/sim/world_sim.hpp): obstacle (ground outside
//                        take-off/landing zones included) and inter-agent
//   min_separation_m     smallest centre-to-centre distance between two vehicles over the mission
//   reached_goal         centre within goal_tolerance_m of the goal at some tick, before any crash
//   time_to_goal_s       sim time of that tick (the mission starts at 0)
//   path_length_m        distance flown until then; mean_speed_mps = path_length / (time_to_goal - take-off)
//   max_speed_mps        until the goal
//   min_obstacle_clearance_m  smallest gap between the vehicle's sphere and an obstacle surface while airborne
//                        (negative = penetration; the ground is not an obstacle here)
//   shortest_path_m      the shortest 2-D path from start to goal on the true map at the flight height keeping
//                        the sphere mission.reference_clearance_m from every obstacle (shortest_path.hpp)
//   path_efficiency      shortest_path_m / path_length_m, for an agent that reached its goal
//   spl                  success weighted by path length (Anderson et al. 2018): the mean over agents of
//                        S * shortest / max(flown, shortest), S = 1 when the agent reached its goal without
//                        a collision

#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/core/timing_stats.hpp"
#include "common/scenario/scenario.hpp"
#include "simulator/physics/physics_world.hpp"
#include "simulator/report/shortest_path.hpp"

namespace swarm::sim {

struct AgentPlanning {
  TimingStats mapping;   // per scan
  TimingStats frontend;
  TimingStats backend;
};

class MissionRecorder {
 public:
  explicit MissionRecorder(const Scenario& scenario);

  // Every control tick, after the world advanced to time t.
  void record(double t, const std::vector<VehicleState>& states);
  void collision(const ContactEpisode& e);
  void rejectedCommand(std::uint32_t agent_id, const std::string& reason);  // agent_id 0 = unknown sender
  void planning(std::uint32_t agent_id, const AgentPlanning& cumulative);   // the agent's latest totals
  // What the agent says it dropped, by reason (its own counts, reported for diagnosis): received samples that
  // failed validation or came from a second process, samples pushed out of a full reader queue, and its
  // writes the middleware refused; and how often it started a new DDS participant (agents only).
  struct Drops {
    std::uint64_t rejected = 0, overflowed = 0, refused_writes = 0, reconnects = 0;
  };
  void agentDrops(std::uint32_t agent_id, const Drops& drops);
  // The world's own: commands and status samples pushed out of its full reader queues, and its refused writes.
  void worldDrops(const Drops& drops) { world_drops_ = drops; }
  // Lockstep: one running tick's wall time [ms], the world's share and the wait for the agents' answers
  // (report lockstep_tick_wall_ms; absent without any).
  void lockstepTick(double world_ms, bool scan_tick, double answers_ms) {
    tick_world_ms_.add(world_ms);
    (scan_tick ? tick_answers_scan_ms_ : tick_answers_other_ms_).add(answers_ms);
  }

  bool reached(std::uint32_t agent_id) const;
  // The agent's shortest reference path (nullopt when start or goal is too close to an obstacle).
  const std::optional<ShortestPath>& shortestPath(std::uint32_t agent_id) const;
  int obstacleCollisions() const { return obstacle_collisions_; }
  int interAgentCollisions() const { return inter_agent_collisions_; }
  std::uint64_t rejectedTotal() const;

  struct Context {
    std::string clock;          // "lockstep" or "realtime"
    bool secure = false;        // under DDS Security
    double sim_time_s = 0.0;
    double wall_time_s = 0.0;
    double run_wall_time_s = 0.0;  // from the first running tick on (without the wait for agents)
    double start_sim_s = 0.0;      // the sim time the run started at (0, or where a resumed mission went on)
    // Realtime only: how much sim time the world let slip because it fell behind its schedule (at the
    // realtime factor asked for), and the latest a tick came after its due time [ms].
    std::optional<double> sim_time_slipped_s;
    std::optional<double> max_tick_lateness_ms;
    bool timed_out = false;
    std::string end_reason;     // why the mission ended
    std::vector<std::uint32_t> lost_agents;
    std::vector<std::uint32_t> restarted_agents;  // a new process took over their id
    std::string scenario_file, qos_file;          // the files the world read (absolute paths)
  };
  bool success() const;
  nlohmann::json report(const Context& context) const;

 private:
  struct Track {
    std::uint32_t id = 0;
    Eigen::Vector3d goal = Eigen::Vector3d::Zero();
    bool has_last = false;
    Eigen::Vector3d last = Eigen::Vector3d::Zero();
    std::optional<double> takeoff_time;
    std::optional<double> goal_time;
    bool crashed = false;
    double path_length = 0.0;
    double max_speed = 0.0;
    double min_clearance = std::numeric_limits<double>::infinity();
    int collisions = 0;
    std::uint64_t rejected = 0;
    VehicleMode last_mode = VehicleMode::kLanded;
    std::optional<ShortestPath> shortest;
  };

  const Scenario& scenario_;
  std::vector<Track> tracks_;
  double min_separation_ = std::numeric_limits<double>::infinity();
  int obstacle_collisions_ = 0;
  int inter_agent_collisions_ = 0;
  std::uint64_t rejected_unknown_ = 0;
  std::map<std::string, std::uint64_t> rejected_reasons_;
  std::map<std::uint32_t, AgentPlanning> planning_;
  std::map<std::uint32_t, Drops> agent_drops_;
  Drops world_drops_;
  TimingStats tick_world_ms_, tick_answers_scan_ms_, tick_answers_other_ms_;
};

// Writes `j` to `path` atomically (temporary file, then rename), so a reader never sees half a report.
void writeJson(const std::string& path, const nlohmann::json& j);

}  // namespace swarm::sim
