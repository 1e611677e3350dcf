#pragma once
// The priority-based front end (paper section 4.1, Alg. 1, Fig. 3). A vehicle plans with RRT* on its 2-D
// grid; then, against every higher-priority vehicle closer than d_che, it checks the part of its new path
// inside the circle of radius r_thr around itself against the parts of their paths inside the same circle. On
// a crossing it searches again, with those parts as forbidden segments (the paper's "search again", steered:
// a fresh random search would mostly find a crossing again), up to `attempts` times within the time budget.
// When that fails it asks the higher-priority vehicle in conflict to re-generate its path (swarm/priority),
// at most `max_escalations` times per peer and once per `escalation_interval`; after that it yields: it
// keeps its crossing path and leaves the timing to the back end's reciprocal term, and says so. Plain mode
// (scenario planner.front_end: plain) is the paper's baseline: a plain RRT (no rewiring, the tree's first path,
// unshortened) with no path checks (Fig. 7's comparison).
//
// No DDS here: peers' paths come in as PeerPath, requests go out as decisions the node publishes.

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agent/front_end/path_geometry.hpp"
#include "agent/front_end/rrt_star.hpp"
#include "agent/mapping/clearance.hpp"
#include "common/config/planner_params.hpp"

namespace swarm::front_end {

struct PeerPath {
  std::uint32_t id = 0;
  int priority = 0;                                    // smaller = higher; ties: smaller id
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // last reported [m]
  Path2D path;                                         // its current path (empty: none yet)
  std::uint32_t version = 0;
};

// The priority rules compare the part of a vehicle's own path inside r_thr, but for the part within this
// distance of the vehicle (twice crossing_clearance): a vehicle that stands on or beside a higher-priority
// path, as in a head-on, must be able to leave it sideways [m].
double exemptRadius(const config::PlannerParams& params);

// Higher priority: smaller priority number, ties broken by the smaller id.
inline bool higherPriority(int prio_a, std::uint32_t id_a, int prio_b, std::uint32_t id_b) {
  return prio_a < prio_b || (prio_a == prio_b && id_a < id_b);
}

struct PriorityDecision {
  PlanResult plan;                          // the path to fly (status kSolved) or why there is none
  int searches = 0;                         // RRT* searches run
  bool conflict = false;                    // the first path crossed a higher-priority path inside r_thr
  bool resolved = true;                     // the final path crosses none
  std::optional<std::uint32_t> ask_replan;  // send PRIORITY_REPLAN_REQUEST to this peer
  std::uint32_t conflict_path_version = 0;  // ... about this version of its path (also for a yield)
  std::uint32_t escalation = 0;             // ... the n-th request for this conflict
  std::optional<std::uint32_t> yielding_to; // gave up escalating: crossing this peer's path (PRIORITY_YIELD)
  std::optional<std::uint32_t> conflict_with;  // unresolved: the highest-priority peer whose path we cross
  std::string reason;                       // for the status and the log
};

class PriorityPlanner {
 public:
  PriorityPlanner(const config::PlannerParams& params, std::uint64_t seed);

  // Plans from `position` to `goal` for vehicle `own_id` of priority `own_priority` at sim time `now`,
  // against the peers' current paths. `hint`: the previous path (sampled first; replanning keeps what it can).
  // `avoid`: a lower-priority peer whose request is being served (its path inside r_thr is avoided if possible).
  PriorityDecision plan(const mapping::Clearance& map, std::uint32_t own_id, int own_priority,
                        const Eigen::Vector2d& position, const Eigen::Vector2d& goal,
                        const std::vector<PeerPath>& peers, double now, const Path2D* hint = nullptr,
                        const PeerPath* avoid = nullptr);

  // The higher-priority path pieces inside r_thr that `path` (flown from `position`) crosses; empty when none.
  std::vector<std::uint32_t> conflicts(std::uint32_t own_id, int own_priority, const Eigen::Vector2d& position,
                                       const Path2D& path, const std::vector<PeerPath>& peers) const;

  bool priorityMode() const { return params_.front_end == "priority"; }
  // Keep the search trees in the decisions' plans (RrtStar::keepTree).
  void keepTrees(bool on) { rrt_.keepTree(on); }

 private:
  std::vector<Segment> forbiddenOf(const PeerPath& peer, const Eigen::Vector2d& position) const;
  bool relevant(std::uint32_t own_id, int own_priority, const Eigen::Vector2d& position, const PeerPath& p) const;

  config::PlannerParams params_;
  RrtStar rrt_;
  struct Escalation {
    int count = 0;
    double last = -1e9;
  };
  std::map<std::uint32_t, Escalation> escalations_;
};

}  // namespace swarm::front_end
