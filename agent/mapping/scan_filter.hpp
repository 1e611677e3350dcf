#pragma once
// Scan pre-processing (PCL): splits a lidar revolution into the returns to map and the rays that saw nothing.
// Returns on the own body or beyond the mapping range, and returns on live peers (their reported positions,
// so that other vehicles do not enter the map as obstacles in the first place), are dropped; the kept returns
// are down-sampled with pcl::VoxelGrid to one per map voxel. A ray without a return, or with one beyond the
// mapping range, becomes a free ray of that range. Returns on the floor of the flight area (known, like its
// bounds; the distance field models it exactly) end free rays instead of entering the map: a floor seen in
// sparse rings would otherwise be a plane full of holes, and OctoMap would store every square metre of it.

#include <Eigen/Core>

#include <vector>

#include "common/config/mapping_params.hpp"
#include "common/types/lidar_scan.hpp"

namespace swarm::mapping {

struct FilteredScan {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // sensor position, world frame [m]
  std::vector<Eigen::Vector3f> hits;                 // down-sampled returns, world frame [m]
  std::vector<Eigen::Vector3f> free_ends;            // ends of rays that saw nothing up to there [m]
  // With near-ray thinning (mapping.near_ray_thinning): where each ray's carving starts, from the sensor [m]
  // (one per entry of hits / free_ends; empty without thinning).
  std::vector<float> hits_from, free_from;
  int returns_in = 0;  // returns in the scan
  int dropped_body = 0, dropped_range = 0, dropped_peer = 0, dropped_floor = 0;
};

class ScanFilter {
 public:
  // body_radius: returns closer than this to the sensor are the own vehicle [m]; floor_z: the ground [m].
  ScanFilter(const config::MappingParams& params, double body_radius, double floor_z);

  // `peers`: reported positions of live peers, world frame [m].
  void apply(const LidarScanData& scan, const std::vector<Eigen::Vector3d>& peers, FilteredScan& out) const;

 private:
  config::MappingParams params_;
  double body_radius_;
  double floor_z_;
};

}  // namespace swarm::mapping
