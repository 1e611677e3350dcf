#pragma once
// The back end's settings (agent/back_end/), scenario section `planner: {optimizer: {...}}`. The dynamic
// limits (v_max, a_max), the knot spacing and the reciprocal term's d_uav, tau and lambda_c are planner-level
// (planner_params.hpp). Defaults follow Usenko et al. 2017's public implementation (ewok) where it gives
// them (docs/algorithm-notes.md), tuned for the proposed mode where said.

namespace swarm::config {

struct BackEndParams {
  int horizon_segments = 7;            // B-spline segments in the optimised planning horizon
  int samples_per_segment = 10;        // sample points per segment for Q_o, Q_c and Q_l
  double endpoint_position_weight = 100.0;  // Q_s: position at the horizon's end vs. the polynomial
  double endpoint_velocity_weight = 10.0;   // Q_s: velocity at the horizon's end vs. the polynomial
  double collision_weight = 1e5;       // Q_o
  double collision_distance = 0.8;     // Q_o starts below this distance of the vehicle centre to obstacles [m]
  double acceleration_weight = 0.1;    // Q_q: integral of squared acceleration
  double jerk_weight = 0.1;            // Q_q: integral of squared jerk
  double snap_weight = 0.1;            // Q_q: integral of squared snap
  double limit_weight = 1000.0;        // Q_l: soft limits on v (v_max), a (a_max), jerk and snap (ewok: 1; that
                                       // loses to Q_o in dense forests: trajectories 50 % above v_max, refused)
  double jerk_max = 0.0;               // [m/s^3] (0: no jerk limit; ewok has none)
  double snap_max = 0.0;               // [m/s^4] (0: no snap limit)
  int max_iterations = 100;            // NLopt evaluations per replan
  double max_time_ms = 20.0;           // NLopt wall-time cap per replan [ms]
  double xtol_rel = 1e-4;              // NLopt relative tolerance on the control points
  double safe_clearance = 0.3;         // a trajectory whose centre comes closer to an obstacle is unsafe [m]
  double peer_margin = 0.2;            // Q_c aims this far beyond d_uav for every peer: it is zero from its distance
                                       // on, so the optimum sits on it [m]
  double separation_margin = 0.05;     // a trajectory must keep d_uav plus this from every peer's (the hard
                                       // check; the controller's tracking error) [m]
  bool peer_check = true;              // refuse a trajectory that breaks the separation from a peer's, and re-plan
                                       // at once on a peer's conflicting new one (false: Q_c alone keeps vehicles
                                       // apart; the clean baseline of the back-end comparison)
  double peer_timeout = 1.0;           // a peer silent (no pose) for longer than this is stale: its keep-out grows [s]
  double stale_growth = 0.5;           // keep-out growth per second of silence beyond peer_timeout, up to 3 m [m/s]
  double trajectory_timeout = 1.5;     // a peer's trajectory older than this, with the peer's pose off it (0.5 m
                                       // beyond its sigma), no longer tells where the peer goes: it is kept clear
                                       // of where it is instead, the keep-out growing as for silence [s]

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.integer("horizon_segments", s.horizon_segments, "", 2, 100);
    v.integer("samples_per_segment", s.samples_per_segment, "", 1, 100);
    v.number("endpoint_position_weight", s.endpoint_position_weight, "", 0.0, 1e12);
    v.number("endpoint_velocity_weight", s.endpoint_velocity_weight, "", 0.0, 1e12);
    v.number("collision_weight", s.collision_weight, "", 0.0, 1e12);
    v.number("collision_distance_m", s.collision_distance, "m", 0.01, 10.0);
    v.number("acceleration_weight", s.acceleration_weight, "", 0.0, 1e12);
    v.number("jerk_weight", s.jerk_weight, "", 0.0, 1e12);
    v.number("snap_weight", s.snap_weight, "", 0.0, 1e12);
    v.number("limit_weight", s.limit_weight, "", 0.0, 1e12);
    v.number("jerk_max", s.jerk_max, "m/s^3", 0.0, 1e6);
    v.number("snap_max", s.snap_max, "m/s^4", 0.0, 1e6);
    v.integer("max_iterations", s.max_iterations, "", 1, 100000);
    v.number("max_time_ms", s.max_time_ms, "ms", 0.1, 10000.0);
    v.number("xtol_rel", s.xtol_rel, "", 1e-12, 1.0);
    v.number("safe_clearance_m", s.safe_clearance, "m", 0.0, 10.0);
    v.number("peer_margin_m", s.peer_margin, "m", 0.0, 10.0);
    v.number("separation_margin_m", s.separation_margin, "m", 0.0, 10.0);
    v.flag("peer_check", s.peer_check);
    v.number("peer_timeout_s", s.peer_timeout, "s", 0.0, 100.0);
    v.number("stale_growth_mps", s.stale_growth, "m/s", 0.0, 100.0);
    v.number("peer_trajectory_timeout_s", s.trajectory_timeout, "s", 0.0, 100.0);
  }
  void validate() const;
};

}  // namespace swarm::config
