#pragma once
// The one validity/clearance interface on the agent's maps, used by the front end (2-D: is this point or
// segment free on the inflated global grid, unknown counting as free) and by the back end (3-D: signed
// distance to the nearest obstacle and its gradient, from the local distance field; and whether a point has
// been seen free, so that a committed trajectory can always stop in space the lidar has observed). Planning
// code sees only this; the maps behind it are updated by Perception between planning cycles.

#include <Eigen/Core>

#include "agent/mapping/distance_field.hpp"
#include "agent/mapping/grid2d.hpp"
#include "agent/mapping/voxel_map.hpp"

namespace swarm::mapping {

class Clearance {
 public:
  // `seen`: the map that tells observed space from unknown (null for a map known in advance: all seen);
  // `seen_half_height`: knownFree looks at the voxels this far above and below a point (the vehicle radius) [m].
  Clearance(const GlobalGrid2D& grid, const DistanceField& field, const RollingVoxelMap* seen = nullptr,
            double seen_half_height = 0.0)
      : grid_(&grid), field_(&field), seen_(seen), seen_half_height_(seen_half_height) {}

  // 2-D, on the inflated grid (vehicle radius + margin already applied): not blocked; unknown is free.
  bool free2D(const Eigen::Vector2d& p) const { return grid_->pointFree(p); }
  bool segmentFree2D(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const { return grid_->segmentFree(a, b); }
  bool known2D(const Eigen::Vector2d& p) const { return grid_->cell(grid_->cellOf(p)) != Cell::kUnknown; }

  // 3-D: signed distance from p to the nearest occupied voxel [m] (negative inside), saturated at
  // maxDistance(); its gradient into *gradient.
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient = nullptr) const {
    return field_->distance(p, gradient);
  }
  double maxDistance() const { return field_->maxDistance(); }
  // Computes the distance field of the last scan now (it is computed on demand: else the first distance()).
  void refreshField() const { field_->refresh(); }
  // 3-D: the lidar has seen the vehicle's place at p free: among the voxels of p's column from
  // seen_half_height below p to as far above it, at least one was observed free and none is occupied (false
  // for unknown space and outside the local window). The column, not p's voxel alone: with channels 2 degrees
  // apart, no ray passes through the sensor's own voxel layer beyond about 9 m, while the layers of the
  // vehicle's height are seen to about 17 m.
  bool knownFree(const Eigen::Vector3d& p) const {
    if (seen_ == nullptr) return true;
    const VoxelIndex lo = seen_->indexOf(p - Eigen::Vector3d(0, 0, seen_half_height_));
    const int top = seen_->indexOf(p + Eigen::Vector3d(0, 0, seen_half_height_)).z();
    bool free = false;
    for (VoxelIndex v = lo; v.z() <= top; ++v.z()) {
      const Occupancy o = seen_->state(v);
      if (o == Occupancy::kOccupied) return false;
      free = free || o == Occupancy::kFree;
    }
    return free;
  }

  const GlobalGrid2D& grid() const { return *grid_; }

 private:
  const GlobalGrid2D* grid_;
  const DistanceField* field_;
  const RollingVoxelMap* seen_;
  double seen_half_height_;
};

}  // namespace swarm::mapping
