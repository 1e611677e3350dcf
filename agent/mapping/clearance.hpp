#pragma once
// The one validity/clearance interface on the agent's maps, used by the front end (2-D: is this point or
// segment free on the inflated global grid, unknown counting as free) and by the back end (3-D: signed
// distance to the nearest obstacle and its gradient, from the local distance field). Planning code sees
// only this; the maps behind it are updated by Perception between planning cycles.

#include <Eigen/Core>

#include "agent/mapping/distance_field.hpp"
#include "agent/mapping/grid2d.hpp"

namespace swarm::mapping {

class Clearance {
 public:
  Clearance(const GlobalGrid2D& grid, const DistanceField& field) : grid_(&grid), field_(&field) {}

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

  const GlobalGrid2D& grid() const { return *grid_; }

 private:
  const GlobalGrid2D* grid_;
  const DistanceField* field_;
};

}  // namespace swarm::mapping
