#pragma once
// The agent's planning settings (scenario section `planner:`), with the paper's defaults where it gives
// them (section 5; docs/algorithm-notes.md lists which ones it leaves open). v_max and a_max are the
// dynamic limits for the whole agent: the front end's time allocation, the back end's soft limits and the
// controller's reference all read them from here.

#include <string>

#include "common/config/back_end_params.hpp"
#include "common/config/controller_params.hpp"
#include "common/config/front_end_params.hpp"
#include "common/config/mapping_params.hpp"

namespace swarm::config {

struct PlannerParams {
  std::string front_end = "priority";   // "priority" (Alg. 1) or "plain" (plain RRT, no path checks, Fig. 7)
  std::string back_end = "proposed";    // "proposed" (with Q_c, eq. 11) or "usenko" (Usenko et al. 2017)
  double v_max = 1.5;                   // [m/s]
  double a_max = 3.0;                   // [m/s^2]
  double replan_rate_hz = 2.0;          // receding-horizon replanning [Hz]
  double grid_cell = 0.2;               // 2-D global grid resolution [m] (paper: 1 m; finer allowed: one voxel,
                                        // so that gaps between trunks stay open, see bench_forest)
  double r_thr = 5.0;                   // path checks only inside this circle around the vehicle [m]
  double d_che = 10.0;                  // path checks only against vehicles closer than this [m]
  double d_uav = 1.0;                   // reciprocal term's safe distance between vehicle centres [m]
  double tau = 0.5;                     // reciprocal term's length scale, eq. (11) [m^2]
  double lambda_c = 1000.0;             // weight of the reciprocal term Q_c (10 loses to the other terms: bench_back_end)
  double knot_interval = 0.5;           // B-spline knot spacing [s]
  double frontend_budget_ms = 50.0;     // front-end time budget per search [ms of CPU time]
  double emergency_distance = 0.6;      // a peer closer than this (centre to centre) makes the agent brake [m]
  double localization_noise = 0.0;      // 1-sigma Gaussian noise on the own position estimate [m]
  double pose_rate_hz = 25.0;           // the own estimate goes out on swarm/pose at this rate, on control ticks
                                        // (every round(1 / (rate dt))-th), and at every tick while waiting [Hz]
  bool peer_down_handling = true;       // test-only: false ignores the clock's word that a peer is counted out,
                                        // so the agent goes on trusting its last trajectory and carving it out of
                                        // the map (the control of the fault tests, which must then fail)
  bool off_trajectory_handling = true;  // test-only: false never takes a live peer for off its last trajectory
                                        // (the control of the silent-trajectory test)
  bool latency_prediction = true;       // test-only: false closes the rotor-speed loop on the state as it came,
                                        // however late (the control of the link-delay tests)
  bool late_failsafe_handling = true;   // test-only: false fails a restarted agent whose take-off its previous
                                        // process's failsafe interrupts, instead of waiting for the vehicle
  ControllerParams controller;          // the cascaded controller's gains and limits
  MappingParams mapping;                // perception: rolling buffer, distance field, 2-D grid
  RrtParams rrt;                        // the front end's search
  BackEndParams optimizer;              // the back end's optimisation (weights, horizon, solver)

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.choice("front_end", s.front_end, {"priority", "plain"});
    v.choice("back_end", s.back_end, {"proposed", "usenko"});
    v.number("v_max", s.v_max, "m/s", 0.1, 20.0);
    v.number("a_max", s.a_max, "m/s^2", 0.1, 50.0);
    v.number("replan_rate_hz", s.replan_rate_hz, "Hz", 0.1, 50.0);
    v.number("grid_cell_m", s.grid_cell, "m", 0.05, 5.0);
    v.number("r_thr", s.r_thr, "m", 0.5, 100.0);
    v.number("d_che", s.d_che, "m", 0.5, 200.0);
    v.number("d_uav", s.d_uav, "m", 0.1, 10.0);
    v.number("tau", s.tau, "m^2", 1e-3, 100.0);
    v.number("lambda_c", s.lambda_c, "", 0.0, 1e9);
    v.number("knot_interval_s", s.knot_interval, "s", 0.05, 5.0);
    v.number("frontend_budget_ms", s.frontend_budget_ms, "ms", 0.1, 10000.0);
    v.number("emergency_distance_m", s.emergency_distance, "m", 0.0, 10.0);
    v.number("localization_noise_m", s.localization_noise, "m", 0.0, 1.0);
    v.number("pose_rate_hz", s.pose_rate_hz, "Hz", 1.0, 1000.0);
    v.flag("peer_down_handling", s.peer_down_handling);
    v.flag("off_trajectory_handling", s.off_trajectory_handling);
    v.flag("latency_prediction", s.latency_prediction);
    v.flag("late_failsafe_handling", s.late_failsafe_handling);
    v.section("controller", s.controller);
    v.section("mapping", s.mapping);
    v.section("rrt", s.rrt);
    v.section("optimizer", s.optimizer);
  }
  void validate() const;
};

}  // namespace swarm::config
