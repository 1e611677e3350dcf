#pragma once
// The front end's search settings (agent/front_end/), scenario section `planner: {rrt: {...}}`. The priority
// rules' distances (r_thr, d_che) and the time budget are planner-level (planner_params.hpp).

namespace swarm::config {

struct RrtParams {
  double step = 3.0;                 // longest tree edge (steering distance) [m]
  double goal_bias = 0.15;           // probability of sampling the goal
  double rewire_radius = 4.0;        // upper bound of the RRT* neighbourhood radius [m]
  int max_iterations = 6000;         // samples per search (the deterministic budget; the time budget also applies)
  int refine_iterations = 1500;      // samples drawn after the first solution to shorten it (0: stop at the first;
                                     // the first solution of a random tree is far from the shortest way)
  int attempts = 3;                  // searches with the conflict constraints before escalating
  int max_escalations = 3;           // re-plan requests to one peer before yielding to it
  double escalation_interval = 2.0;  // at most one re-plan request per peer per this time [s]
  double crossing_clearance = 0.75;  // paths closer than this count as crossing, parallel and collinear ones
                                     // included: two vehicle radii and a margin [m] (0: intersection only; 1 m
                                     // made four crossing vehicles in forests fly 4 % longer, bench_forest)
  double progress_timeout = 6.0;     // no progress towards the goal for this long triggers a re-plan [s]
  double escape_radius = 1.0;        // a start inside the inflation leaves to a free cell within this [m]

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.number("step_m", s.step, "m", 0.1, 50.0);
    v.number("goal_bias", s.goal_bias, "", 0.0, 1.0);
    v.number("rewire_radius_m", s.rewire_radius, "m", 0.0, 50.0);
    v.integer("max_iterations", s.max_iterations, "", 10, 10000000);
    v.integer("refine_iterations", s.refine_iterations, "", 0, 10000000);
    v.integer("attempts", s.attempts, "", 1, 100);
    v.integer("max_escalations", s.max_escalations, "", 0, 100);
    v.number("escalation_interval_s", s.escalation_interval, "s", 0.0, 100.0);
    v.number("crossing_clearance_m", s.crossing_clearance, "m", 0.0, 10.0);
    v.number("progress_timeout_s", s.progress_timeout, "s", 0.5, 1000.0);
    v.number("escape_radius_m", s.escape_radius, "m", 0.0, 10.0);
  }
  void validate() const;
};

}  // namespace swarm::config
