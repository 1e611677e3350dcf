#pragma once
// The local Euclidean signed distance field for the optimiser's obstacle cost: a box around the vehicle
// (esdf_size_xy plus esdf_max_distance on every side horizontally, the window's full height), recomputed from
// the rolling buffer after every scan with the exact linear-time transform of Felzenszwalb & Huttenlocher
// (three 1-D passes, lines without an occupied voxel skipped), so its cost per scan is bounded by the box (not
// by what changed or by where the vehicle has been). Unknown voxels count as free.
//
// distance(p) is the smaller of the floor's distance (the flight area's floor is known, like its bounds: exact,
// gradient +z) and the obstacles': the trilinear interpolation of the voxel-centre values (distance to the
// nearest occupied voxel's centre; -1 voxel in occupied voxels), saturated at esdf_max_distance, with the
// interpolant's gradient. A surface point lies within sqrt(3)/2 voxel of its voxel's centre, so away from the
// surface layer the values are within one voxel of the true distance to the surfaces seen. The lidar sees
// only an obstacle's skin, so there is no meaningful depth inside one: "inside" is the occupied layer itself.
// Outside the box the obstacle part is esdf_max_distance with a zero gradient.
//
// The field is computed on demand: update() records the map and the centre of the last scan, and the first
// query after it computes the box. Most scans are followed by no query (the planner replans a few times a
// second, the lidar scans ten), and a query sees exactly the field the last scan would have computed.

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "agent/mapping/voxel_map.hpp"
#include "common/config/mapping_params.hpp"

namespace swarm::mapping {

class DistanceField {
 public:
  DistanceField(const config::MappingParams& params, double floor_z);

  // The box is now centred (horizontally) at `centre` over `map`, which must outlive the field and change only
  // through the next update() (the next scan).
  void update(const RollingVoxelMap& map, const Eigen::Vector3d& centre);

  // Signed distance [m] at p; its gradient into *gradient when given.
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient = nullptr) const;
  double maxDistance() const { return max_distance_; }
  bool valid() const {
    refresh();
    return !values_.empty();
  }
  // The box [min, max) the field covers, world frame [m].
  Eigen::Vector3d boxMin() const {
    refresh();
    return box_min_.cast<double>() * voxel_;
  }
  Eigen::Vector3d boxMax() const {
    refresh();
    return (box_min_ + dims_).cast<double>() * voxel_;
  }
  // Computes the box of the last update() now, if no query has since (else the first query does).
  void refresh() const {
    if (pending_ != nullptr) compute();
  }
  // Boxes computed so far (at most one per update()), and the thread CPU time they took [ms].
  std::uint64_t computed() const { return computed_; }
  double computeMs() const { return compute_ms_; }

  std::size_t memoryBytes() const;

 private:
  void compute() const;
  double obstacleDistance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const;
  float at(int x, int y, int z) const {
    return values_[(static_cast<std::size_t>(x) * dims_.y() + y) * dims_.z() + z];
  }
  void transform(std::vector<float>& f) const;  // squared EDT in place, voxel units

  double voxel_;
  double max_distance_;
  double floor_z_;
  int half_xy_;                      // voxels from the centre to the box edge
  // What the last update() asked for, until a query computes it (the computed state below is a cache of it).
  mutable const RollingVoxelMap* pending_ = nullptr;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  mutable VoxelIndex box_min_ = VoxelIndex::Zero();
  mutable VoxelIndex dims_ = VoxelIndex::Zero();
  mutable std::vector<float> values_;   // signed distance [m], x-major, z contiguous
  mutable std::vector<float> outside_;  // squared distance to the nearest occupied voxel [voxels^2]
  mutable std::vector<float> line_f_, line_d_, line_z_;
  mutable std::vector<int> line_v_;
  mutable std::uint64_t computed_ = 0;
  mutable double compute_ms_ = 0.0;
};

}  // namespace swarm::mapping
