#pragma once
// One agent's planning pipeline between its maps and its controller (no DDS): the priority-based front end
// (agent/front_end) decides the guidance path and talks to peers through priority messages, the receding
// horizon (agent/back_end) turns the path into the B-spline the controller flies, against the peers' shared
// trajectories. The process loop calls step() every control tick; the work happens at the replan rate or
// when a trigger fires:
//   front end: no path yet; the path ahead is blocked on the grid (checked after every scan); a new crossing
//     with a higher-priority path inside r_thr (priority mode); no progress towards the goal for
//     progress_timeout; a peer asks this agent to re-plan; the peer it asked has re-planned.
//   back end: every 1 / replan_rate (2 Hz) at the agent's own phase (replan_offset: agents of a swarm
//     replan at different ticks, so that two never commit against each other's previous trajectory), at once
//     after a new path, and at once when a peer's new trajectory comes closer to ours than the separation the
//     check requires (a peer that committed at the same tick, or one that brakes).
// What it produces (paths, priority messages, trajectories) the node publishes on swarm/path, swarm/priority
// and swarm/trajectory.

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/back_end/receding_horizon.hpp"
#include "agent/front_end/priority_planner.hpp"
#include "agent/mapping/clearance.hpp"
#include "agent/planning/shared_data.hpp"
#include "common/config/planner_params.hpp"

namespace swarm::planning {

struct PlanningInput {
  double time = 0.0;                                   // sim time [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // own estimate [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s]
  bool active = false;     // the mission is in flight (flying or braking): plan
  bool following = false;  // the controller is tracking the trajectory (false while braking: start over)
  bool map_updated = false;                            // a scan was integrated since the last call
  bool plan_trajectory = true;  // run the back end (false: the vehicle flies a given reference)
  // Required (step() throws std::invalid_argument without them):
  const mapping::Clearance* map = nullptr;
  const std::vector<PeerState>* peers = nullptr;
  const std::vector<PriorityMessage>* messages = nullptr;  // received since the last call
};

struct PlanningOutput {
  std::optional<SharedPath> path;              // publish on swarm/path
  std::vector<PriorityMessage> messages;       // publish on swarm/priority
  std::optional<SharedTrajectory> trajectory;  // publish on swarm/trajectory
  bool safe = true;                            // false: this replan found no safe trajectory (brake)
  double frontend_ms = -1.0;                   // CPU time of the front end if it ran [ms]
  double backend_ms = -1.0;                    // CPU time of the back end if it ran [ms]
  std::string log;                             // what happened, for the log (empty: nothing worth saying)
};

// What the world does with a vehicle whose agent stopped answering (world.failsafe_timeout_s): it keeps the
// last command this long, then hovers where it is and lands. A peer the world counts out is kept clear of
// where its last pose says it was, by as far as it can drift before that hover.
struct PeerFailsafe {
  double timeout_s = 0.5;  // world.failsafe_timeout_s
};

struct AgentGoal {
  std::uint32_t id = 0;
  int priority = 0;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  double replan_offset = 0.0;  // periodic back-end runs at replan_offset + k / replan_rate_hz [s]
};

// The newest run of the back end, for tests and the results harness (what the optimiser did and cost).
struct BackEndRun {
  double time = -1.0;   // sim time it ran at (-1: never) [s]
  double cpu_ms = 0.0;  // CPU time of the whole replan (min-snap, optimisation, checks) [ms]
  back_end::HorizonResult result;
};

// The newest run of the front end (what it searched and decided).
struct FrontEndRun {
  double time = -1.0;  // sim time it ran at (-1: never) [s]
  std::string trigger;
  front_end::PriorityDecision decision;  // its plan holds the search tree when keepInternals is on
};

class AgentPlanner {
 public:
  AgentPlanner(const config::PlannerParams& params, const AgentGoal& me, std::uint64_t seed,
               const PeerFailsafe& failsafe = {});

  PlanningOutput step(const PlanningInput& in);
  // Number the next path and trajectory after these (a restarted agent continues its previous process's
  // versions, which its peers still hold). Before the first step.
  void continueVersionsAfter(std::uint32_t path_version, std::uint32_t trajectory_version) {
    path_.version = std::max(path_.version, path_version);
    trajectory_version_ = std::max(trajectory_version_, trajectory_version);
  }

  // A frozen front end (the scenario's `guidance:`): `path`, start to goal, is the guidance once and for all; the
  // front end never searches. Before the first step.
  void freezeGuidance(front_end::Path2D path) { frozen_path_ = std::move(path); }
  // What the controller should track (null until the first safe trajectory).
  const UniformBSpline* trajectory() const { return horizon_.hasTrajectory() ? &horizon_.trajectory() : nullptr; }
  const SharedPath& path() const { return path_; }
  // Why the front end is where it is ("waiting for agent 2 to re-plan", "yielding to agent 1", ...).
  const std::string& detail() const { return detail_; }
  std::uint64_t replans() const { return replans_; }
  // The peers counted out (the world's liveness flag), ascending.
  std::vector<std::uint32_t> peersDown() const { return sorted(down_); }
  // The live peers whose last trajectory no longer explains them, ascending.
  std::vector<std::uint32_t> peersOffTrajectory() const { return sorted(uncertain_); }
  const BackEndRun& lastBackEnd() const { return last_backend_; }
  const FrontEndRun& lastFrontEnd() const { return last_frontend_run_; }
  // Keep the front end's search trees in lastFrontEnd() (for one tick's plot; off by default).
  void keepInternals(bool on) { front_end_.keepTrees(on); }

 private:
  static std::vector<std::uint32_t> sorted(std::vector<std::uint32_t> ids) {
    std::sort(ids.begin(), ids.end());
    return ids;
  }
  std::string frontEndTrigger(const PlanningInput& in, const std::vector<front_end::PeerPath>& peers);
  void runFrontEnd(const PlanningInput& in, const std::vector<front_end::PeerPath>& peers,
                   const std::string& trigger, PlanningOutput& out);
  void runBackEnd(const PlanningInput& in, const std::vector<back_end::PeerTrajectory>& peers, PlanningOutput& out);
  // The peers the back end plans against; a peer whose trajectory became uncertain is said once in `log`.
  std::vector<back_end::PeerTrajectory> peerTrajectories(const PlanningInput& in, std::string& log);
  // A peer's trajectory that changed since the last call, comes closer to ours than the check allows, and is
  // ours to fix (check-recheck, see the .cpp); one that is the peer's to fix is only said in `log`.
  std::string newPeerConflict(const PlanningInput& in, const std::vector<back_end::PeerTrajectory>& peers,
                              std::string& log);
  double nextSlot(double time) const;
  bool blockedAhead(const mapping::Clearance& map, const Eigen::Vector2d& position) const;
  PriorityMessage message(PriorityKind kind, std::uint32_t target, double time) const;

  config::PlannerParams params_;
  AgentGoal me_;
  std::optional<front_end::Path2D> frozen_path_;
  BackEndRun last_backend_;
  FrontEndRun last_frontend_run_;
  PeerFailsafe failsafe_;
  front_end::PriorityPlanner front_end_;
  back_end::RecedingHorizon horizon_;

  SharedPath path_;
  front_end::Path2D path2d_;
  std::string detail_;
  std::uint64_t replans_ = 0;
  std::uint32_t trajectory_version_ = 0;
  double last_frontend_ = -1e9, next_backend_ = -1e9, last_heartbeat_ = -1e9;
  double best_distance_ = 1e18, best_distance_time_ = 0.0;
  bool have_map_ = false, blocked_ = false, need_backend_ = false;
  std::vector<std::uint32_t> requests_;        // lower-priority peers that asked us to re-plan
  bool fresh_request_ = false;                 // ... not tried yet (tried ones wait for the replan period)
  std::optional<std::uint32_t> waiting_on_;    // we asked this peer to re-plan
  std::uint32_t waiting_on_version_ = 0;       // ... whose path had this version
  std::optional<std::uint32_t> yielding_to_;
  // The higher-priority peers' path versions the current path was checked against.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> checked_against_;
  // The peers' trajectory versions our current trajectory was checked against (or seen since).
  std::vector<std::pair<std::uint32_t, std::uint32_t>> trajectories_seen_;
  double committed_at_ = -1e9;           // sim time of our newest trajectory [s]
  std::vector<std::uint32_t> uncertain_;  // peers whose trajectory no longer explains them
  std::vector<std::uint32_t> down_;       // peers the world counts out (crashed, lost, failsafe)
};

}  // namespace swarm::planning
