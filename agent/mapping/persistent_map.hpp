#pragma once
// The persistent 3-D map: an OctoMap occupancy octree at the rolling buffer's voxel size, fed not with raw
// scans (OctoMap's insertPointCloud of one 16 x 360 scan takes 0.3-2.7 s) but with the occupancy flips the
// rolling buffer found (a voxel became occupied, or an occupied one was carved free): a few hundred node
// updates per scan, the same knowledge. When the buffer moves back over a region it has forgotten, the octree
// re-seeds the entering slabs, and at the end of a mission it is written as a `.bt` file for octovis.

#include <octomap/OcTree.h>

#include <string>
#include <vector>

#include "agent/mapping/voxel_map.hpp"

namespace swarm::mapping {

class PersistentMap {
 public:
  explicit PersistentMap(double voxel);

  // Copies the current state of the flipped voxels from `map`.
  void apply(const RollingVoxelMap& map, const std::vector<VoxelIndex>& flips);
  // Re-seeds the global voxel box [min, max) of `map` (which has just entered its window) from the octree.
  void seed(RollingVoxelMap& map, const VoxelIndex& min, const VoxelIndex& max) const;

  bool occupied(const Eigen::Vector3d& p) const;  // false for unknown
  std::size_t occupiedLeaves() const;
  std::size_t memoryBytes() const { return tree_.memoryUsage(); }
  // Writes the octree as OctoMap's binary .bt (maximum-likelihood occupancy); throws when it cannot.
  void save(const std::string& path);

 private:
  octomap::OcTree tree_;
  double voxel_;
};

}  // namespace swarm::mapping
