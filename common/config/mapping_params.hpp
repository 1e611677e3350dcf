#pragma once
// The agent's perception settings (agent/mapping/), scenario section `planner: {mapping: {...}}`.
// The 3-D structures share one voxel size so that the rolling buffer's voxels map 1:1 onto OctoMap leaves.

namespace swarm::config {

struct MappingParams {
  double voxel = 0.2;               // voxel edge of the rolling buffer, the distance field and OctoMap [m]
  double local_size_xy = 32.0;      // horizontal edge of the rolling occupancy buffer around the vehicle [m]
  double local_recenter = 2.0;      // the buffer moves when the vehicle is this far from its centre [m]
  double max_range = 20.0;          // returns farther than this are treated as no return (carved to here) [m]
  double esdf_size_xy = 12.0;       // horizontal edge of the distance field's box around the vehicle [m]
  double esdf_max_distance = 2.0;   // distances saturate here (the optimiser's costs act closer) [m]
  double hit_log_odds = 0.85;       // log-odds added by a return in a voxel
  double miss_log_odds = -0.4;      // log-odds added by a ray passing through a voxel
  double min_log_odds = -2.0;       // clamping (makes a voxel changeable again within a few scans)
  double max_log_odds = 3.5;
  double band_min_above_ground = 0.3;  // the 2-D projection takes occupied voxels from this height ... [m]
  double band_max = 4.0;               // ... up to this height above the ground [m]
  double inflation_margin = 0.15;   // the 2-D grid is inflated by the vehicle radius plus this [m] (measured from
                                    // occupied cell centres, which lie up to a cell inside the surface)
  double peer_mask_radius = 0.5;    // returns this close to a live peer's reported position are dropped [m]
  bool near_ray_thinning = true;    // near the sensor, only some rays carve (agent/mapping/scan_filter.cpp)

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v.number("voxel_m", s.voxel, "m", 0.05, 1.0);
    v.number("local_size_xy_m", s.local_size_xy, "m", 4.0, 100.0);
    v.number("local_recenter_m", s.local_recenter, "m", 0.2, 20.0);
    v.number("max_range_m", s.max_range, "m", 1.0, 200.0);
    v.number("esdf_size_xy_m", s.esdf_size_xy, "m", 1.0, 50.0);
    v.number("esdf_max_distance_m", s.esdf_max_distance, "m", 0.2, 10.0);
    v.number("hit_log_odds", s.hit_log_odds, "", 0.05, 6.0);  // stored in steps of 0.05 in one byte
    v.number("miss_log_odds", s.miss_log_odds, "", -6.0, -0.05);
    v.number("min_log_odds", s.min_log_odds, "", -6.0, -0.05);
    v.number("max_log_odds", s.max_log_odds, "", 0.05, 6.0);
    v.number("band_min_above_ground_m", s.band_min_above_ground, "m", 0.0, 10.0);
    v.number("band_max_m", s.band_max, "m", 0.1, 100.0);
    v.number("inflation_margin_m", s.inflation_margin, "m", 0.0, 5.0);
    v.number("peer_mask_radius_m", s.peer_mask_radius, "m", 0.0, 5.0);
    v.flag("near_ray_thinning", s.near_ray_thinning);
  }
  void validate() const;
};

}  // namespace swarm::config
